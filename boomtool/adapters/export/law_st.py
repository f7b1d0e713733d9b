"""The law (:mod:`boomtool.core.control.law_source`) printed as IEC 61131-3 Structured Text
for the step's function block (``templates/st/step.st.j2`` includes it).

Pure law functions become ST FUNCTIONs (named inputs; constants as literals, since a FUNCTION
cannot see the block's). Every other function is written inline where it is called, with its
locals renamed ``<function>_<name>`` (all of them the block's VARs): an ST FUNCTION cannot read
the block's calibratable VAR_INPUTs nor return arrays. ``control_step`` is the block's body.

Names: ``K.x`` is the VAR CONSTANT ``X`` (the printer lists the ones used), ``cal.x`` the
VAR_INPUT ``x``, ``F.X`` the constant ``FLAG_X``, ``state.q`` the input ``q``, ``cmd.x`` the
input ``x``, ``mem.x`` the VAR ``mem_x``, ``out.x`` the output ``x``, the schedule the instance
``sched``, ``has_mem`` the VAR ``memory``; 2-D arrays are flattened row-major.
"""

from __future__ import annotations

import ast
import copy
from collections.abc import Callable
from dataclasses import dataclass, field

from boomtool.adapters.export.law_print import (
    ATOM,
    BIN_PREC,
    CMP_PREC,
    INDENT,
    UNARY,
    BlockPrinter,
    comment_lines,
    comparison,
    infix,
    logical,
    wrap_all,
)
from boomtool.core.control.law_source import (
    INTRINSICS,
    Function,
    Law,
    Type,
    call_name,
    comment_text,
    loop_count,
    name_of,
)
from boomtool.core.errors import ExportError

_STTYPE = {"f32": "REAL", "u32": "DINT", "u8": "BYTE", "bool": "BOOL"}
_BIN = {ast.Mult: "*", ast.Div: "/", ast.Add: "+", ast.Sub: "-", ast.BitAnd: "AND", ast.BitOr: "OR"}
_CMP = {ast.Lt: "<", ast.Gt: ">", ast.LtE: "<=", ast.GtE: ">=", ast.Eq: "=", ast.NotEq: "<>"}
_CALLS = {"sqrt": "SQRT", "sin": "SIN", "cos": "COS", "abs": "ABS", "min": "MIN", "max": "MAX"}
#: intrinsics with an ST form of their own: LIMIT takes (lo, v, hi); the finite test and floor
#: are the template's FUNCTIONs; a joint's bit is the block's BITS constant
_FORMS = {
    "clamp": "LIMIT({1}, {0}, {2})",
    "isfinite": "{p}_finite({0})",
    "floor": "{p}_floor({0})",
    "bit": "BITS[{0}]",
}
_SCHEDULE_FIELDS = {"d3_dr": "law_dr", "d3_dz": "law_dz"}
ST_BREAKS = (" AND ", " OR ", " + ", " - ", " * ", " / ")
#: IEC 61131-3 keywords a law name must not spell (compared upper-case).
KEYWORDS = frozenset(
    {
        "AND",
        "OR",
        "XOR",
        "NOT",
        "MOD",
        "IF",
        "THEN",
        "ELSIF",
        "ELSE",
        "END_IF",
        "FOR",
        "TO",
        "BY",
        "DO",
        "END_FOR",
        "WHILE",
        "REPEAT",
        "UNTIL",
        "END_WHILE",
        "END_REPEAT",
        "CASE",
        "OF",
        "END_CASE",
        "EXIT",
        "RETURN",
        "VAR",
        "VAR_INPUT",
        "VAR_OUTPUT",
        "VAR_IN_OUT",
        "VAR_TEMP",
        "VAR_GLOBAL",
        "CONSTANT",
        "END_VAR",
        "FUNCTION",
        "END_FUNCTION",
        "FUNCTION_BLOCK",
        "END_FUNCTION_BLOCK",
        "PROGRAM",
        "END_PROGRAM",
        "TRUE",
        "FALSE",
        "AT",
        "ARRAY",
        "STRUCT",
        "END_STRUCT",
        "TYPE",
        "END_TYPE",
        "REAL",
        "LREAL",
        "INT",
        "DINT",
        "SINT",
        "BYTE",
        "WORD",
        "DWORD",
        "BOOL",
        "TIME",
        "STRING",
        "ON",
    }
)


@dataclass
class Binding:
    """What a parameter of an inlined function stands for: a scalar's text, or an array's
    base name, element offset (text, "" for none) and dimensions."""

    text: str
    offset: str = ""
    dims: tuple[int, ...] = ()


@dataclass
class Frame:
    fn: Function
    prefix: str
    bindings: dict[str, Binding] = field(default_factory=dict)
    result: str | None = None
    pure: bool = False


def st_int(value: int) -> str:
    return str(int(value))


class StPrinter(BlockPrinter):
    """Prints the law for the ST block of prefix ``prefix``. constants: the ST initial value
    of each K (``K.name`` -> text); reserved: the block's own names (inputs, outputs,
    memory), which no law local may take."""

    COMMENT = ("(*", "*)")

    def __init__(
        self,
        law: Law,
        prefix: str,
        constants: dict[str, str],
        real: Callable[[float], str],
        reserved: set[str],
    ):
        self.law = law
        self.p = prefix
        self.constants = constants
        self.real = real
        self.reserved = {name.upper() for name in reserved}
        self.declared: dict[str, Type] = {}
        self.used_constants: list[str] = []
        self.stack: list[Frame] = []

    @property
    def frame(self) -> Frame:
        return self.stack[-1]

    # -- names ---------------------------------------------------------------------------
    def declare(self, name: str, kind: Type) -> None:
        before = self.declared.get(name)
        if before is not None:
            if before.scalar != kind.scalar or before.dims != kind.dims:
                raise ExportError(f"law: the ST variable {name} has two types")
            return
        clash = [n for n in self.declared if n.upper() == name.upper()]
        if clash or name.upper() in self.reserved or name.upper() in KEYWORDS:
            raise ExportError(
                f"law: the ST name {name!r} is taken (names are "
                "case-insensitive in ST): rename it in step.law"
            )
        self.declared[name] = Type(kind.scalar, kind.dims)

    def local(self, name: str) -> str:
        frame = self.frame
        kind = frame.fn.locals[name]
        if frame.pure:
            return name
        full = frame.prefix + name
        if not kind.is_struct:
            self.declare(full, kind)
        return full

    def _name(self, node: ast.Name) -> str:
        name = node.id
        frame = self.frame
        if name in frame.bindings:
            return frame.bindings[name].text
        if name == "INF":
            return "BIG"
        if name == "has_mem":
            return "memory"
        kind = frame.fn.type_of_name(name)
        if kind is None:
            raise ExportError(f"law line {node.lineno}: unknown name {name}")
        if kind.is_struct:
            return "sched" if kind.scalar == "Schedule" else name
        if frame.pure and any(p == name for p, _ in frame.fn.params):
            return name
        return self.local(name)

    def _attribute(self, node: ast.Attribute) -> str:
        owner = node.value.id  # type: ignore[attr-defined]
        attr = node.attr
        if owner == "K":
            if self.frame.pure:
                return self.constants[attr]
            if attr not in self.used_constants:
                self.used_constants.append(attr)
            return attr.upper()
        if owner == "cal":
            return attr
        if owner == "F":
            return f"FLAG_{attr}"
        kind = self.frame.fn.type_of_name(owner)
        struct = kind.scalar if kind is not None else ""
        if struct == "State" or struct == "Command" or struct == "Output":
            return attr
        if struct == "Mem":
            return f"mem_{attr}"
        if struct == "Schedule":  # the schedule block's gradient of the d3 surface itself
            return f"sched.{_SCHEDULE_FIELDS.get(attr, attr)}"
        raise ExportError(f"law line {node.lineno}: {owner}.{attr}")

    def _array(self, node: ast.expr) -> tuple[str, str, tuple[int, ...]]:
        """An array expression: (base text, offset text, dimensions)."""
        if isinstance(node, ast.Name) and node.id in self.frame.bindings:
            b = self.frame.bindings[node.id]
            return b.text, b.offset, b.dims
        kind = self.law.type_of(self.frame.fn, node)
        return self.expr(node)[0], "", kind.dims

    def _subscript(self, node: ast.Subscript) -> str:
        base, offset, dims = self._array(node.value)
        indices = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        texts = [self.expr(i) for i in indices]
        if len(texts) == 2:
            row, col = texts
            width = dims[1] if len(dims) == 2 else None
            if width is None:
                raise ExportError(f"law line {node.lineno}: two indices into a 1-d array")
            index = _add(_mul(row, width), col)
        else:
            index = texts[0]
        if offset:
            index = _add(index, (offset, ATOM))
        return f"{base}[{index[0]}]"

    # -- expressions ---------------------------------------------------------------------
    def expr(self, node: ast.expr) -> tuple[str, int]:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool):
                return ("TRUE" if node.value else "FALSE"), ATOM
            if isinstance(node.value, int):
                return st_int(node.value), ATOM
            if isinstance(node.value, float):
                return self.real(node.value), ATOM
            raise ExportError(f"law line {node.lineno}: literal {node.value!r}")
        if isinstance(node, ast.Name):
            return self._name(node), ATOM
        if isinstance(node, ast.Attribute):
            return self._attribute(node), ATOM
        if isinstance(node, ast.Subscript):
            return self._subscript(node), ATOM
        if isinstance(node, ast.UnaryOp):
            text, prec = self.expr(node.operand)
            inner = text if prec == ATOM else f"({text})"
            if isinstance(node.op, ast.Not):
                return f"NOT {inner}", UNARY
            if isinstance(node.op, ast.USub):
                return f"-{inner}", UNARY
            raise ExportError(f"law line {node.lineno}: unary {type(node.op).__name__}")
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            left = self.expr(node.left)
            right = self.expr(node.right)
            if op in (ast.RShift, ast.LShift):
                name = "SHR" if op is ast.RShift else "SHL"
                return f"{name}({left[0]}, {right[0]})", ATOM
            return infix(left, _BIN[op], right, BIN_PREC[op])
        if isinstance(node, ast.Compare):
            cmp, lhs, rhs = comparison(node)
            return infix(self.expr(lhs), _CMP[cmp], self.expr(rhs), CMP_PREC[cmp], chain=False)
        if isinstance(node, ast.BoolOp):
            return logical(node, [self.expr(v) for v in node.values], (" AND ", " OR "))
        if isinstance(node, ast.Call):
            return self._call(node), ATOM
        if isinstance(node, ast.IfExp):
            raise ExportError(
                f"law line {node.lineno}: in ST a conditional value is a whole "
                "assignment (x = a if c else b)"
            )
        raise ExportError(f"law line {node.lineno}: cannot print {type(node).__name__}")

    def _call(self, node: ast.Call) -> str:
        name = call_name(node)
        args = [self.expr(a)[0] for a in node.args]
        if name in _CALLS:
            return f"{_CALLS[name]}({', '.join(args)})"
        if name in _FORMS:
            return _FORMS[name].format(*args, p=self.p)
        if name in INTRINSICS:
            raise ExportError(f"law: no ST form of {name}")
        callee = self.law.function(name)
        if not callee.pure:
            raise ExportError(
                f"law line {node.lineno}: {name} is written inline in ST: call "
                "it as a statement (x = f(...) or f(...))"
            )
        named = ", ".join(f"{p} := {a}" for (p, _), a in zip(callee.params, args, strict=True))
        return f"{self.p}_{name}({named})"

    # -- statements ----------------------------------------------------------------------
    def _assign(self, target: str, value: ast.expr, depth: int, out: list[str]) -> None:
        pad = INDENT * depth
        if isinstance(value, ast.IfExp):
            out.append(f"{pad}IF {self.expr(value.test)[0]} THEN")
            self._assign(target, value.body, depth + 1, out)
            out.append(f"{pad}ELSE")
            self._assign(target, value.orelse, depth + 1, out)
            out.append(f"{pad}END_IF;")
            return
        if (
            isinstance(value, ast.Call)
            and call_name(value) in self.law.functions
            and not self.law.functions[call_name(value)].pure
        ):
            self.inline(value, depth, out, target)
            return
        out.append(f"{pad}{target} := {self.expr(value)[0]};")

    def statement(self, stmt: ast.stmt, depth: int, out: list[str]) -> None:
        pad = INDENT * depth
        frame = self.frame
        if isinstance(stmt, ast.AnnAssign):
            name = name_of(stmt.target)
            if frame.fn.locals[name].is_struct or stmt.value is None:
                if not frame.pure:
                    self.local(name)
                return
            if self._alias(name, stmt.value):
                return
            text = self.expr(stmt.target)[0]
            if isinstance(stmt.value, ast.List):
                for k, item in enumerate(stmt.value.elts):
                    out.append(f"{pad}{text}[{k}] := {self.expr(item)[0]};")
                return
            self._assign(text, stmt.value, depth, out)
        elif isinstance(stmt, ast.Assign):
            self._assign(self.expr(stmt.targets[0])[0], stmt.value, depth, out)
        elif isinstance(stmt, ast.AugAssign):
            combined = ast.BinOp(left=copy_load(stmt.target), op=stmt.op, right=stmt.value)
            ast.copy_location(combined, stmt)
            out.append(f"{pad}{self.expr(stmt.target)[0]} := {self.expr(combined)[0]};")
        elif isinstance(stmt, ast.If):
            self._if(stmt, depth, out)
        elif isinstance(stmt, ast.For):
            var = self.expr(stmt.target)[0]
            count = loop_count(stmt)
            if isinstance(count, ast.Constant) and isinstance(count.value, int):
                top = st_int(int(count.value) - 1)
            else:
                top = f"{self.expr(count)[0]} - 1"
            out.append(f"{pad}FOR {var} := 0 TO {top} DO")
            self.block(stmt.body, depth + 1, out)
            out.append(f"{pad}END_FOR;")
        elif isinstance(stmt, ast.Return):
            self._return(stmt, depth, out)
        elif isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call):
            name = call_name(stmt.value)
            if name == "schedule_law":
                r, z = (self.expr(a)[0] for a in stmt.value.args[:2])
                out.append(f"{pad}sched(r := {r}, z := {z});")
            else:
                self.inline(stmt.value, depth, out, None)
        elif isinstance(stmt, ast.Pass):
            return
        else:
            raise ExportError(f"law line {stmt.lineno}: statement {type(stmt).__name__}")

    def _alias(self, name: str, value: ast.expr) -> bool:
        """A top-level local that only copies the block input of its own name (dt = cmd.dt)
        is that input in ST."""
        frame = self.frame
        if (
            frame.prefix == ""
            and not frame.pure
            and isinstance(value, ast.Attribute)
            and value.attr == name
            and self._attribute(value) == name
            and _assigned_once(frame.fn, name)
        ):
            frame.bindings[name] = Binding(name)
            return True
        return False

    def _return(self, stmt: ast.Return, depth: int, out: list[str]) -> None:
        frame = self.frame
        pad = INDENT * depth
        last = stmt is frame.fn.body[-1]
        if frame.pure:
            if stmt.value is not None:
                self._assign(f"{self.p}_{frame.fn.name}", stmt.value, depth, out)
            if not last:
                out.append(f"{pad}RETURN;")
            return
        if frame.prefix == "":
            out.append(f"{pad}RETURN;")
            return
        if not last:
            raise ExportError(
                f"law line {stmt.lineno}: {frame.fn.name} is written inline in "
                "ST: it may return only at its end"
            )
        if stmt.value is not None and frame.result is not None:
            self._assign(frame.result, stmt.value, depth, out)

    def _if(self, stmt: ast.If, depth: int, out: list[str]) -> None:
        pad = INDENT * depth
        out.append(f"{pad}IF {self.expr(stmt.test)[0]} THEN")
        self.block(stmt.body, depth + 1, out)
        orelse = stmt.orelse
        while len(orelse) == 1 and isinstance(orelse[0], ast.If):
            out.append(f"{pad}ELSIF {self.expr(orelse[0].test)[0]} THEN")
            self.block(orelse[0].body, depth + 1, out)
            orelse = orelse[0].orelse
        if orelse and any(comment_text(s) is None and not isinstance(s, ast.Pass) for s in orelse):
            out.append(f"{pad}ELSE")
            self.block(orelse, depth + 1, out)
        out.append(f"{pad}END_IF;")

    def inline(self, call: ast.Call, depth: int, out: list[str], result: str | None) -> None:
        """The body of a non-pure function in place of ``call``."""
        callee = self.law.function(call_name(call))
        if any(f.fn is callee for f in self.stack):
            raise ExportError(f"law: {callee.name} calls itself")
        frame = Frame(callee, f"{callee.name}_", result=result)
        pad = INDENT * depth
        setup: list[str] = []
        out_names = {
            a.id
            for a, (_, t) in zip(call.args, callee.params, strict=True)
            if t.mode == "out" and isinstance(a, ast.Name)
        }
        for arg, (pname, ptype) in zip(call.args, callee.params, strict=True):
            if ptype.is_struct:
                continue
            if ptype.is_array:
                if isinstance(arg, ast.Subscript) and isinstance(arg.slice, ast.Slice):
                    base, offset, dims = self._array(arg.value)
                    start = self.expr(arg.slice.lower)  # type: ignore[arg-type]
                    offset_text = _add((offset, ATOM), start)[0] if offset else start[0]
                    frame.bindings[pname] = Binding(base, offset_text, dims)
                else:
                    base, offset, dims = self._array(arg)
                    frame.bindings[pname] = Binding(base, offset, dims)
            elif (
                ptype.mode == "out"
                or isinstance(arg, ast.Constant)
                or (
                    isinstance(arg, ast.Name)
                    and pname not in callee.assigned
                    and arg.id not in out_names
                )
            ):
                frame.bindings[pname] = Binding(self.expr(arg)[0])
            else:
                temp = frame.prefix + pname
                self.declare(temp, ptype)
                setup.append(f"{pad}{temp} := {self.expr(arg)[0]};")
                frame.bindings[pname] = Binding(temp)
        out.append(f"{pad}(* {callee.name} *)")
        out.extend(setup)
        self.stack.append(frame)
        try:
            self.block(callee.body, depth, out)
        finally:
            self.stack.pop()

    # -- whole pieces --------------------------------------------------------------------
    def function(self, fn: Function) -> list[str]:
        """A pure law function as an ST FUNCTION."""
        self.stack.append(Frame(fn, "", pure=True))
        try:
            lines = [f"FUNCTION {self.p}_{fn.name} : {_STTYPE[fn.result or 'f32']}"]
            lines.extend(self.comment(comment_lines(fn.doc), ""))
            lines.append("VAR_INPUT")
            lines.extend(f"{INDENT}{name} : {_STTYPE[t.scalar]};" for name, t in fn.params)
            lines.append("END_VAR")
            locals_ = [(n, t) for n, t in fn.locals.items() if all(n != p for p, _ in fn.params)]
            if locals_:
                lines.append("VAR")
                lines.extend(f"{INDENT}{n} : {_decl_type(t)};" for n, t in locals_)
                lines.append("END_VAR")
            self.block(fn.body, 0, lines)
            lines.append("END_FUNCTION")
        finally:
            self.stack.pop()
        return wrap_all(lines, ST_BREAKS)

    def body(self, name: str, depth: int = 0) -> list[str]:
        """The statements of function ``name`` as the block's (its locals unprefixed)."""
        fn = self.law.function(name)
        self.stack.append(Frame(fn, ""))
        lines: list[str] = []
        try:
            self.block(fn.body, depth, lines)
        finally:
            self.stack.pop()
        return wrap_all(lines, ST_BREAKS)

    def call(self, text: str, depth: int) -> list[str]:
        """The statements of one law call ``text`` (e.g. ``memory_init(mem)``) in the block,
        as control_step would make it."""
        node = ast.parse(text).body[0]
        if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)):
            raise ExportError(f"law: {text!r} is not a call")
        self.stack.append(Frame(self.law.function("control_step"), ""))
        lines: list[str] = []
        try:
            self.inline(node.value, depth, lines, None)
        finally:
            self.stack.pop()
        return wrap_all(lines, ST_BREAKS)

    def declarations(self) -> list[str]:
        """The VAR lines of every block-level variable the printed code uses."""
        return [f"{INDENT}{n} : {_decl_type(t)};" for n, t in self.declared.items()]

    def constant_declarations(self) -> list[str]:
        """The VAR CONSTANT lines of the constants the printed code uses."""
        lines = []
        for name in self.used_constants:
            kind = self.law.globals["K"][name]
            note = self.law.comments.get(f"K.{name}")
            line = f"{INDENT}{name.upper()} : {_decl_type(kind)} := {self.constants[name]};"
            if note and len(line) + len(note) + 7 <= 100:
                line += f" (* {note} *)"
            elif note:
                lines.append(f"{INDENT}(* {note} *)")
            lines.append(line)
        return wrap_all(lines, (", ",))


def copy_load(node: ast.expr) -> ast.expr:
    """``node`` as a value (a copy with Load contexts)."""
    new = copy.deepcopy(node)
    for sub in ast.walk(new):
        if hasattr(sub, "ctx"):
            sub.ctx = ast.Load()
    return new


def _assigned_once(fn: Function, name: str) -> bool:
    count = 0
    for stmt in fn.body:
        for sub in ast.walk(stmt):
            if isinstance(sub, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
                targets = sub.targets if isinstance(sub, ast.Assign) else [sub.target]
                count += sum(isinstance(t, ast.Name) and t.id == name for t in targets)
    return count == 1


def _decl_type(kind: Type) -> str:
    base = _STTYPE[kind.scalar]
    if not kind.dims:
        return base
    size = 1
    for d in kind.dims:
        size *= d
    return f"ARRAY[0..{size - 1}] OF {base}"


def _mul(text: tuple[str, int], factor: int) -> tuple[str, int]:
    if text[0].isdigit():
        return st_int(int(text[0]) * factor), ATOM
    return infix(text, "*", (str(factor), ATOM), BIN_PREC[ast.Mult])


def _add(left: tuple[str, int], right: tuple[str, int]) -> tuple[str, int]:
    if left[0].isdigit() and right[0].isdigit():
        return st_int(int(left[0]) + int(right[0])), ATOM
    if right[0] == "0":
        return left
    if left[0] == "0":
        return right
    return infix(left, "+", right, BIN_PREC[ast.Add])
