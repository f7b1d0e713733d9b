"""The law (:mod:`boomtool.core.control.law_source`) printed as C99 for the float step
(``templates/c/boom.c.j2`` includes it): one C function per law function, ``static`` unless
exported, MISRA-minded (explicit parentheses, ``U`` and ``f`` suffixes, truth values as
``uint8_t`` compared with ``0U``, every ``else if`` chain closed by an ``else``).

Names: ``K.x`` and ``cal.x`` are ``<prefix>_x`` (the template declares them), ``F.X`` is
``<PREFIX>_STEP_X``, the structures are pointers (``state->q``), ``has_mem`` is
``mem != NULL``; the intrinsics ``min``, ``max``, ``clamp`` and ``bit`` are the template's
``<prefix>_minf``, ``_maxf``, ``_clampf`` and ``_bit``.
"""

from __future__ import annotations

import ast

from boomtool.adapters.export.law_print import (
    ATOM,
    BIN_PREC,
    CMP_PREC,
    COND,
    EQ,
    INDENT,
    UNARY,
    BlockPrinter,
    comment_lines,
    comparison,
    infix,
    logical,
    operand,
    wrap_all,
)
from boomtool.core.control.law_source import (
    Function,
    Law,
    Type,
    call_name,
    loop_count,
    name_of,
)
from boomtool.core.errors import ExportError

_CTYPE = {"f32": "float", "u32": "uint32_t", "u8": "uint8_t", "bool": "uint8_t"}
_STRUCT = {
    "State": ("state_t", True),
    "Command": ("command_t", True),
    "Mem": ("memory_t", False),
    "Output": ("output_t", False),
    "Schedule": ("schedule_t", False),
}
_BIN = {
    ast.Mult: "*",
    ast.Div: "/",
    ast.Add: "+",
    ast.Sub: "-",
    ast.RShift: ">>",
    ast.LShift: "<<",
    ast.BitAnd: "&",
    ast.BitOr: "|",
}
_CMP = {ast.Lt: "<", ast.Gt: ">", ast.LtE: "<=", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}
_MATH = {"sqrt": "sqrtf", "sin": "sinf", "cos": "cosf", "abs": "fabsf", "floor": "floorf"}
_HELPERS = {"min": "minf", "max": "maxf", "clamp": "clampf", "bit": "bit"}
#: Where a long line may break (before these).
C_BREAKS = (" && ", " || ", " ? ", " : ", " + ", " - ", " * ", " / ")


def c_float_literal(value: float) -> str:
    """A float literal of the law as C: Python's shortest repr with an ``f``."""
    text = repr(float(value))
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


class CPrinter(BlockPrinter):
    """Prints the law's functions as C for prefix ``prefix``."""

    def __init__(self, law: Law, prefix: str):
        self.law = law
        self.p = prefix
        self.P = prefix.upper()
        self.fn: Function | None = None

    # -- expressions: (text, precedence) ----------------------------------------------------
    def value(self, node: ast.expr, want: Type | None = None) -> tuple[str, int]:
        """``node`` as a value (truth values as 0U / 1U)."""
        fn = self._fn()
        kind = self.law.type_of(fn, node)
        if kind.scalar == "bool" and not kind.is_array and self._is_condition(node):
            text, _ = self.cond(node)
            return f"({text}) ? 1U : 0U", COND
        return self._expr(node, want)

    def _fn(self) -> Function:
        if self.fn is None:
            raise ExportError("law: no function being printed")
        return self.fn

    def _is_condition(self, node: ast.expr) -> bool:
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            return True
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return True
        if isinstance(node, ast.Name) and node.id == "has_mem":
            return True
        return isinstance(node, ast.Call) and call_name(node) == "isfinite"

    def cond(self, node: ast.expr) -> tuple[str, int]:
        """``node`` as a C controlling expression (essentially boolean)."""
        if isinstance(node, ast.Compare):
            op, left, right = comparison(node)
            prec = CMP_PREC[op]
            return infix(self._expr(left), _CMP[op], self._expr(right), prec, chain=False)
        if isinstance(node, ast.BoolOp):
            return logical(node, [self.cond(v) for v in node.values], (" && ", " || "))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            inner = node.operand
            if isinstance(inner, ast.Call) and call_name(inner) == "isfinite":
                return f"isfinite({self._expr(inner.args[0])[0]}) == 0", EQ
            if not self._is_condition(inner):
                return f"{self._expr(inner)[0]} == 0U", EQ
            text, prec = self.cond(inner)
            return f"!({text})" if prec != ATOM else f"!{text}", UNARY
        if isinstance(node, ast.Name) and node.id == "has_mem":
            return "mem != NULL", EQ
        if isinstance(node, ast.Call) and call_name(node) == "isfinite":
            return f"isfinite({self._expr(node.args[0])[0]}) != 0", EQ
        kind = self.law.type_of(self._fn(), node)
        if kind.scalar != "bool":
            raise ExportError(f"law line {node.lineno}: a condition must be a truth value")
        return f"{self._expr(node)[0]} != 0U", EQ

    def _expr(self, node: ast.expr, want: Type | None = None) -> tuple[str, int]:
        if isinstance(node, ast.Constant):
            return self._constant(node), ATOM
        if isinstance(node, ast.Name):
            return self._name(node.id), ATOM
        if isinstance(node, ast.Attribute):
            return self._attribute(node), ATOM
        if isinstance(node, ast.Subscript):
            return self._subscript(node), ATOM
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not) or self._is_condition(node):
                return self.value(node)
            if not isinstance(node.op, ast.USub):
                raise ExportError(f"law line {node.lineno}: unary {type(node.op).__name__}")
            text, prec = self._expr(node.operand)
            return "-" + (text if prec == ATOM else f"({text})"), UNARY
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            if op not in BIN_PREC:
                raise ExportError(f"law line {node.lineno}: operator {op.__name__}")
            return infix(self._expr(node.left), _BIN[op], self._expr(node.right), BIN_PREC[op])
        if isinstance(node, ast.IfExp):
            test, _ = self.cond(node.test)
            body, bp = self.value(node.body)
            other, op_ = self.value(node.orelse)
            return (
                f"({test}) ? {operand(body, bp, COND, False)} : {operand(other, op_, COND, False)}"
            ), COND
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            return self.value(node)
        if isinstance(node, ast.Call):
            return self._call(node), ATOM
        raise ExportError(f"law line {node.lineno}: cannot print {type(node).__name__}")

    def _constant(self, node: ast.Constant) -> str:
        if isinstance(node.value, bool):
            return "1U" if node.value else "0U"
        if isinstance(node.value, int):
            return f"{node.value}U"
        if isinstance(node.value, float):
            return c_float_literal(node.value)
        raise ExportError(f"law line {node.lineno}: literal {node.value!r}")

    def _name(self, name: str) -> str:
        if name == "INF":
            return "INFINITY"
        kind = self._fn().type_of_name(name)
        if kind is not None and kind.mode == "out" and not kind.is_array:
            return f"(*{name})"
        return name

    def _attribute(self, node: ast.Attribute) -> str:
        owner = node.value.id  # type: ignore[attr-defined]
        if owner in ("K", "cal"):
            return f"{self.p}_{node.attr}"
        if owner == "F":
            return f"{self.P}_STEP_{node.attr}"
        kind = self._fn().type_of_name(owner)
        arrow = (
            "."
            if kind is not None
            and kind.mode == "value"
            and owner not in (n for n, _ in self._fn().params)
            else "->"
        )
        return f"{owner}{arrow}{node.attr}"

    def _subscript(self, node: ast.Subscript) -> str:
        base, _ = self._expr(node.value)
        indices = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        return base + "".join(f"[{_index(self._expr(i)[0])}]" for i in indices)

    def _call(self, node: ast.Call) -> str:
        name = call_name(node)
        args = node.args
        if name in _MATH:
            return f"{_MATH[name]}({self._expr(args[0])[0]})"
        if name in _HELPERS:
            return f"{self.p}_{_HELPERS[name]}({', '.join(self._expr(a)[0] for a in args)})"
        if name == "schedule_law":
            return (
                f"{self.p}_schedule_law({self._expr(args[0])[0]}, "
                f"{self._expr(args[1])[0]}, &{self._expr(args[2])[0]})"
            )
        callee = self.law.function(name)
        texts = [
            self._argument(arg, ptype) for arg, (_, ptype) in zip(args, callee.params, strict=True)
        ]
        return f"{self.p}_{name}({', '.join(texts)})"

    def _argument(self, arg: ast.expr, ptype: Type) -> str:
        if ptype.is_struct:
            return self._expr(arg)[0]
        if ptype.is_array:
            if isinstance(arg, ast.Subscript) and isinstance(arg.slice, ast.Slice):
                start = arg.slice.lower
                if start is None or arg.slice.upper is not None:
                    raise ExportError(f"law line {arg.lineno}: array arguments slice as a[k:]")
                return f"&{self._expr(arg.value)[0]}[{_index(self._expr(start)[0])}]"
            return self._expr(arg)[0]
        if ptype.mode == "out":
            if isinstance(arg, ast.Name):
                kind = self._fn().type_of_name(arg.id)
                if kind is not None and kind.mode == "out":
                    return arg.id
            return "&" + self._expr(arg)[0]
        return self.value(arg, ptype)[0]

    # -- statements ----------------------------------------------------------------------
    def function(self, fn: Function) -> list[str]:
        """The C text of ``fn`` (its comment, signature and body)."""
        self.fn = fn
        lines: list[str] = []
        if fn.doc:
            lines.append("/*")
            lines.extend(f" * {line}".rstrip() for line in comment_lines(fn.doc))
            lines.append(" */")
        result = "void" if fn.result is None else _CTYPE[fn.result]
        params = ", ".join(self._param(n, t) for n, t in fn.params) or "void"
        static = "" if fn.exported else "static "
        lines.append(f"{static}{result} {self.p}_{fn.name}({params})")
        lines.append("{")
        body: list[str] = []
        for var in fn.loop_vars:
            body.append(f"{INDENT}uint32_t {var};")
        used = {n.id for s in fn.body for n in ast.walk(s) if isinstance(n, ast.Name)}
        for name, _ in fn.params:
            if name not in used:
                body.append(f"{INDENT}(void){name};")
        self.block(fn.body, 1, body)
        lines.extend(body)
        lines.append("}")
        self.fn = None
        return wrap_all(lines, C_BREAKS)

    def _param(self, name: str, ptype: Type) -> str:
        if ptype.is_struct:
            struct, read_only = _STRUCT[ptype.scalar]
            return f"{'const ' if read_only else ''}{self.p}_{struct} *{name}"
        ctype = _CTYPE[ptype.scalar]
        if ptype.is_array:
            dims = "".join(f"[{d}]" for d in ptype.dims)
            const = "const " if ptype.mode == "in" and len(ptype.dims) == 1 else ""
            return f"{const}{ctype} {name}{dims}"
        if ptype.mode == "out":
            return f"{ctype} *{name}"
        return f"{ctype} {name}"

    def statement(self, stmt: ast.stmt, depth: int, out: list[str]) -> None:
        pad = INDENT * depth
        fn = self._fn()
        if isinstance(stmt, ast.AnnAssign):
            name = name_of(stmt.target)
            kind = fn.locals[name]
            if kind.is_struct:
                out.append(f"{pad}{self.p}_{_STRUCT[kind.scalar][0]} {name};")
                return
            dims = "".join(f"[{d}]" for d in kind.dims)
            decl = f"{pad}{_CTYPE[kind.scalar]} {name}{dims}"
            if stmt.value is None:
                out.append(decl + ";")
            elif isinstance(stmt.value, ast.List):
                items = ", ".join(self.value(v)[0] for v in stmt.value.elts)
                out.append(f"{decl} = {{ {items} }};")
            else:
                out.append(f"{decl} = {self._assigned(stmt.value, kind)};")
        elif isinstance(stmt, ast.Assign):
            if len(stmt.targets) != 1:
                raise ExportError(f"law line {stmt.lineno}: one target per assignment")
            target = stmt.targets[0]
            kind = self.law.type_of(fn, target)
            out.append(f"{pad}{self._target(target)} = {self._assigned(stmt.value, kind)};")
        elif isinstance(stmt, ast.AugAssign):
            op = _BIN[type(stmt.op)]
            out.append(f"{pad}{self._target(stmt.target)} {op}= {self.value(stmt.value)[0]};")
        elif isinstance(stmt, ast.If):
            self._if(stmt, depth, out, "if")
        elif isinstance(stmt, ast.For):
            var = name_of(stmt.target)
            count = loop_count(stmt)
            out.append(f"{pad}for ({var} = 0U; {var} < {self._expr(count)[0]}; {var}++) {{")
            self.block(stmt.body, depth + 1, out)
            out.append(f"{pad}}}")
        elif isinstance(stmt, ast.Return):
            if stmt.value is None:
                out.append(f"{pad}return;")
            else:
                out.append(f"{pad}return {self._assigned(stmt.value, Type(fn.result or 'f32'))};")
        elif isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call):
            name = call_name(stmt.value)
            call = self._call(stmt.value)
            has_value = name in self.law.functions and self.law.functions[name].result
            out.append(f"{pad}{'(void)' if has_value else ''}{call};")
        elif isinstance(stmt, ast.Pass):
            return
        else:
            raise ExportError(f"law line {stmt.lineno}: statement {type(stmt).__name__}")

    def _assigned(self, value: ast.expr, kind: Type) -> str:
        if (
            kind.scalar == "u8"
            and isinstance(value, ast.BinOp)
            and isinstance(value.op, (ast.BitOr, ast.BitAnd))
        ):
            return f"(uint8_t)({self._expr(value)[0]})"
        return self.value(value, kind)[0]

    def _target(self, node: ast.expr) -> str:
        if isinstance(node, ast.Name):
            kind = self._fn().type_of_name(node.id)
            if kind is not None and kind.mode == "out" and not kind.is_array:
                return f"*{node.id}"
            return node.id
        return self._expr(node)[0]

    def _if(self, stmt: ast.If, depth: int, out: list[str], word: str) -> None:
        pad = INDENT * depth
        test, _ = self.cond(stmt.test)
        if word == "if":
            out.append(f"{pad}if ({test}) {{")
        else:
            out[-1] = f"{pad}}} else if ({test}) {{"
        self.block(stmt.body, depth + 1, out)
        out.append(f"{pad}}}")
        orelse = stmt.orelse
        if len(orelse) == 1 and isinstance(orelse[0], ast.If):
            self._if(orelse[0], depth, out, "else if")
        elif orelse:
            out[-1] = f"{pad}}} else {{"
            self.block(orelse, depth + 1, out)
            out.append(f"{pad}}}")
        elif word == "else if":
            out[-1] = f"{pad}}} else {{"
            out.append(f"{pad}{INDENT}/* no other case */")
            out.append(f"{pad}}}")


def _index(text: str) -> str:
    """A constant index without its U (``q[0]``, as C programmers write it)."""
    return text[:-1] if text.endswith("U") and text[:-1].isdigit() else text


def print_c(law: Law, prefix: str) -> str:
    """Every function of ``law`` as C, in the law's order, separated by blank lines."""
    printer = CPrinter(law, prefix)
    return "\n\n".join("\n".join(printer.function(fn)) for fn in law.functions.values()) + "\n"
