"""The generated steps' law as a typed program: :func:`parse_law` reads the step description
(``step.law`` beside this module, a small language in Python's syntax: its docstring says what
it allows) into :class:`Law`, with the switches (``OPT.x``) resolved, every name typed and every
construct checked, for the C and Structured Text printers
(:mod:`boomtool.adapters.export.law_c`, :mod:`boomtool.adapters.export.law_st`).

Pure: the caller reads the text (the core does no file I/O).
"""

from __future__ import annotations

import ast
import copy
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from boomtool.core.errors import ExportError

#: The scalar types: binary32, an index or count, a flag byte, a truth value.
SCALARS = ("f32", "u32", "u8", "bool")
#: The structures the step reads and writes (declared in the law's classes).
STRUCTS = ("State", "Command", "Mem", "Output", "Schedule")
#: Namespaces of global names (declared in the law's classes).
GLOBALS = ("K", "cal", "F")

#: Built-in functions: name -> (argument count, result type; "arg" = the first argument's).
INTRINSICS: dict[str, tuple[int, str]] = {
    "sqrt": (1, "f32"),
    "sin": (1, "f32"),
    "cos": (1, "f32"),
    "abs": (1, "f32"),
    "floor": (1, "f32"),
    "min": (2, "f32"),
    "max": (2, "f32"),
    "clamp": (3, "f32"),
    "isfinite": (1, "bool"),
    "bit": (1, "u8"),
}
#: Built-in procedures: name -> argument count.
BUILTIN_PROCEDURES = {"schedule_law": 3}


@dataclass(frozen=True)
class Type:
    """A value's type: a scalar with optional array dimensions; a parameter's mode ("value",
    "in": a read-only array, "out": written by the callee) or a structure's name."""

    scalar: str
    dims: tuple[int, ...] = ()
    mode: str = "value"

    @property
    def is_array(self) -> bool:
        return bool(self.dims)

    @property
    def is_struct(self) -> bool:
        return self.scalar in STRUCTS

    def element(self, count: int) -> Type:
        """The type after ``count`` indices."""
        if count > len(self.dims):
            raise ExportError(f"law: {count} indices into a {len(self.dims)}-d array")
        return Type(self.scalar, self.dims[count:])


@dataclass
class Function:
    """One function of the law: its parameters in order, its result type (None: none), its
    docstring, its body (statements, switches resolved) and its local types."""

    name: str
    params: list[tuple[str, Type]]
    result: str | None
    doc: str
    body: list[ast.stmt]
    exported: bool
    locals: dict[str, Type] = field(default_factory=dict)
    loop_vars: list[str] = field(default_factory=list)
    assigned: set[str] = field(default_factory=set)
    pure: bool = False

    def type_of_name(self, name: str) -> Type | None:
        for pname, ptype in self.params:
            if pname == name:
                return ptype
        return self.locals.get(name)


@dataclass
class Law:
    """The parsed law: functions in order, the global namespaces' members and their comments,
    and the structures' fields."""

    functions: dict[str, Function]
    globals: dict[str, dict[str, Type]]
    structs: dict[str, dict[str, Type]]
    comments: dict[str, str]
    doc: str

    def function(self, name: str) -> Function:
        try:
            return self.functions[name]
        except KeyError:
            raise ExportError(f"law: no function {name!r}") from None

    # -- expression types ----------------------------------------------------------------
    def type_of(self, fn: Function, node: ast.expr) -> Type:
        """The type of expression ``node`` inside ``fn``; ExportError for what does not type."""
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool):
                return Type("bool")
            if isinstance(node.value, int):
                return Type("u32")
            if isinstance(node.value, float):
                return Type("f32")
            raise _error(node, f"literal {node.value!r}")
        if isinstance(node, ast.Name):
            if node.id == "INF":
                return Type("f32")
            if node.id == "has_mem":
                return Type("bool")
            found = fn.type_of_name(node.id)
            if found is None:
                raise _error(node, f"unknown name {node.id!r} in {fn.name}")
            return found
        if isinstance(node, ast.Attribute):
            return self._attribute(fn, node)
        if isinstance(node, ast.Subscript):
            base = self.type_of(fn, node.value)
            count = len(node.slice.elts) if isinstance(node.slice, ast.Tuple) else 1
            return base.element(count)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not):
                return Type("bool")
            return self.type_of(fn, node.operand)
        if isinstance(node, ast.BinOp):
            left = self.type_of(fn, node.left)
            return Type(left.scalar)
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            return Type("bool")
        if isinstance(node, ast.IfExp):
            return self.type_of(fn, node.body)
        if isinstance(node, ast.Call):
            return self._call_type(fn, node)
        raise _error(node, f"expression {ast.dump(node)[:60]}")

    def _attribute(self, fn: Function, node: ast.Attribute) -> Type:
        if not isinstance(node.value, ast.Name):
            raise _error(node, "only name.field attributes")
        owner = node.value.id
        if owner in self.globals:
            members = self.globals[owner]
        else:
            holder = fn.type_of_name(owner)
            if holder is None or not holder.is_struct:
                raise _error(node, f"{owner!r} is not a structure")
            members = self.structs[holder.scalar]
        if node.attr not in members:
            raise _error(node, f"{owner}.{node.attr} is not declared")
        return members[node.attr]

    def _call_type(self, fn: Function, node: ast.Call) -> Type:
        name = call_name(node)
        if name in INTRINSICS:
            count, result = INTRINSICS[name]
            if len(node.args) != count:
                raise _error(node, f"{name} takes {count} arguments")
            return Type(result)
        callee = self.function(name)
        if callee.result is None:
            raise _error(node, f"{name} has no value")
        return Type(callee.result)


def _error(node: ast.AST, what: str) -> ExportError:
    return ExportError(f"law line {getattr(node, 'lineno', '?')}: {what}")


def call_name(node: ast.Call) -> str:
    """The called function's name (the law calls names only)."""
    if not isinstance(node.func, ast.Name):
        raise _error(node, "only calls of names")
    return node.func.id


def name_of(node: ast.AST) -> str:
    """The identifier of a plain name (a declared variable, a loop variable)."""
    if not isinstance(node, ast.Name):
        raise _error(node, "a plain name is needed here")
    return node.id


def loop_count(node: ast.For) -> ast.expr:
    """The count of ``for v in range(count)``."""
    call = node.iter
    if not (
        isinstance(call, ast.Call)
        and isinstance(call.func, ast.Name)
        and call.func.id == "range"
        and len(call.args) == 1
    ):
        raise _error(node, "loops run over range(count)")
    return call.args[0]


def comment_text(node: ast.stmt) -> str | None:
    """The text of a bare string statement (a comment), else None."""
    if (
        isinstance(node, ast.Expr)
        and isinstance(node.value, ast.Constant)
        and isinstance(node.value.value, str)
    ):
        return node.value.value
    return None


def _parse_type(node: ast.expr) -> Type:
    """A type annotation: f32, f32[4], f32[2, 3], In[...], Out[...] or a structure."""
    if isinstance(node, ast.Name):
        if node.id in SCALARS or node.id in STRUCTS:
            return Type(node.id)
        raise _error(node, f"unknown type {node.id!r}")
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
        head = node.value.id
        if head in ("In", "Out"):
            inner = _parse_type(node.slice)
            if head == "In" and not inner.is_array:
                raise _error(node, "In[...] is for arrays (scalars pass by value)")
            return Type(inner.scalar, inner.dims, head.lower())
        if head in SCALARS:
            dims = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            if not all(isinstance(d, ast.Constant) and isinstance(d.value, int) for d in dims):
                raise _error(node, "array sizes are integer literals")
            return Type(head, tuple(int(d.value) for d in dims))  # type: ignore[attr-defined]
    raise _error(node, "unknown type annotation")


class _Resolver(ast.NodeTransformer):
    """Resolves ``OPT.x`` switches: an ``if OPT.x:`` keeps one branch (spliced in), an
    ``a if OPT.x else b`` one value."""

    def __init__(self, options: Mapping[str, bool]):
        self.options = options

    def switch(self, node: ast.expr) -> bool | None:
        negate = False
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            node, negate = node.operand, True
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id == "OPT"
        ):
            if node.attr not in self.options:
                raise _error(node, f"unknown switch OPT.{node.attr}")
            return bool(self.options[node.attr]) != negate
        return None

    def block(self, body: list[ast.stmt]) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for stmt in body:
            if isinstance(stmt, ast.If):
                value = self.switch(stmt.test)
                if value is not None:
                    out.extend(self.block(stmt.body if value else stmt.orelse))
                    continue
            new = self.visit(stmt)
            out.append(new)
        return out

    def generic_visit(self, node: ast.AST) -> ast.AST:
        for name in ("body", "orelse"):
            if isinstance(getattr(node, name, None), list) and not isinstance(node, ast.IfExp):
                setattr(node, name, self.block(getattr(node, name)))
        for name, value in ast.iter_fields(node):
            if name in ("body", "orelse") and not isinstance(node, ast.IfExp):
                continue
            if isinstance(value, ast.AST):
                setattr(node, name, self.visit(value))
            elif isinstance(value, list):
                setattr(node, name, [self.visit(v) if isinstance(v, ast.AST) else v for v in value])
        return node

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        value = self.switch(node.test)
        if value is not None:
            chosen: ast.AST = self.visit(node.body if value else node.orelse)
            return chosen
        return self.generic_visit(node)


def _class_members(node: ast.ClassDef) -> tuple[dict[str, Type], dict[str, str]]:
    members: dict[str, Type] = {}
    comments: dict[str, str] = {}
    last: str | None = None
    for stmt in node.body:
        text = comment_text(stmt)
        if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
            last = stmt.target.id
            members[last] = _parse_type(stmt.annotation)
        elif text is not None and last is not None:
            comments[last] = text
        elif text is None:
            raise _error(stmt, f"class {node.name}: only typed fields")
    return members, comments


def _walk_body(body: list[ast.stmt]) -> Iterator[ast.AST]:
    """Every node of ``body`` except inside type annotations."""
    todo: list[ast.AST] = list(body)
    while todo:
        node = todo.pop()
        yield node
        for name, value in ast.iter_fields(node):
            if isinstance(node, ast.AnnAssign) and name == "annotation":
                continue
            if isinstance(value, ast.AST):
                todo.append(value)
            elif isinstance(value, list):
                todo.extend(v for v in value if isinstance(v, ast.AST))


def _function(node: ast.FunctionDef, resolver: _Resolver) -> Function:
    params: list[tuple[str, Type]] = []
    for arg in node.args.args:
        if arg.annotation is None:
            raise _error(node, f"{node.name}: parameter {arg.arg} has no type")
        params.append((arg.arg, _parse_type(arg.annotation)))
    result: str | None = None
    if node.returns is not None and not (
        isinstance(node.returns, ast.Constant) and node.returns.value is None
    ):
        rtype = _parse_type(node.returns)
        if rtype.is_array or rtype.is_struct:
            raise _error(node, f"{node.name}: results are scalars")
        result = rtype.scalar
    exported = any(isinstance(d, ast.Name) and d.id == "export" for d in node.decorator_list)
    body = list(node.body)
    doc = ast.get_docstring(node) or ""
    if doc:
        body = body[1:]
    fn = Function(node.name, params, result, doc, resolver.block(copy.deepcopy(body)), exported)
    for sub in _walk_body(fn.body):
        if isinstance(sub, ast.AnnAssign) and isinstance(sub.target, ast.Name):
            declared = _parse_type(sub.annotation)
            before = fn.locals.get(sub.target.id)
            if before is not None and before != declared:
                raise _error(sub, f"{node.name}: {sub.target.id} declared as two types")
            fn.locals[sub.target.id] = declared
        elif isinstance(sub, ast.For):
            if not isinstance(sub.target, ast.Name):
                raise _error(sub, "for loops run one name")
            if sub.target.id not in fn.loop_vars:
                fn.loop_vars.append(sub.target.id)
            fn.locals.setdefault(sub.target.id, Type("u32"))
        if isinstance(sub, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
            targets = sub.targets if isinstance(sub, ast.Assign) else [sub.target]
            for target in targets:
                if isinstance(target, ast.Name):
                    fn.assigned.add(target.id)
    return fn


_STRUCT_READS = ("cal",)


def _is_pure(fn: Function, law: Law) -> bool:
    """Scalar parameters by value, reading no calibratable, structure or memory, calling only
    pure functions and intrinsics."""
    if any(t.is_array or t.is_struct or t.mode != "value" for _, t in fn.params):
        return False
    for sub in _walk_body(fn.body):
        if (
            isinstance(sub, ast.Attribute)
            and isinstance(sub.value, ast.Name)
            and sub.value.id in _STRUCT_READS
        ):
            return False
        if isinstance(sub, ast.Name) and sub.id == "has_mem":
            return False
        if isinstance(sub, ast.Call):
            name = call_name(sub)
            if name in BUILTIN_PROCEDURES:
                return False
            if name not in INTRINSICS and not law.function(name).pure:
                return False
    return True


def parse_law(text: str, options: Mapping[str, bool]) -> Law:
    """The law in ``text`` with the switches ``options`` (OPT.name -> on) resolved; ExportError
    (naming the line) for anything outside the language."""
    try:
        tree = ast.parse(text)
    except SyntaxError as exc:
        raise ExportError(f"law line {exc.lineno}: {exc.msg}") from None
    resolver = _Resolver(options)
    body = resolver.block(tree.body)
    doc = ast.get_docstring(tree) or ""
    law = Law({}, {}, {}, {}, doc)
    for node in body:
        if isinstance(node, ast.ClassDef):
            members, comments = _class_members(node)
            if node.name in GLOBALS:
                law.globals[node.name] = members
                law.comments.update({f"{node.name}.{k}": v for k, v in comments.items()})
            elif node.name in STRUCTS:
                law.structs[node.name] = members
            else:
                raise _error(node, f"unknown class {node.name}")
        elif isinstance(node, ast.FunctionDef):
            if node.name in law.functions or node.name in INTRINSICS:
                raise _error(node, f"{node.name} defined twice")
            fn = _function(node, resolver)
            law.functions[fn.name] = fn
            fn.pure = _is_pure(fn, law)
        elif comment_text(node) is None:
            raise _error(node, "only classes and functions at the top level")
    for fn in law.functions.values():
        _check(law, fn)
    return law


def _check(law: Law, fn: Function) -> None:
    """Every expression types and every call names a known function with the right count."""
    for sub in _walk_body(fn.body):
        if isinstance(sub, ast.Call):
            name = call_name(sub)
            if name == "range":
                if len(sub.args) != 1:
                    raise _error(sub, "range takes one argument (the count)")
                continue
            if name in BUILTIN_PROCEDURES:
                if len(sub.args) != BUILTIN_PROCEDURES[name]:
                    raise _error(sub, f"{name} takes {BUILTIN_PROCEDURES[name]} arguments")
                continue
            if name in INTRINSICS:
                law.type_of(fn, sub)
                continue
            callee = law.function(name)
            if len(sub.args) != len(callee.params) or sub.keywords:
                raise _error(sub, f"{name} takes {len(callee.params)} positional arguments")
        elif isinstance(sub, (ast.Name, ast.Attribute)) and isinstance(
            getattr(sub, "ctx", None), ast.Load
        ):
            if isinstance(sub, ast.Name) and (
                sub.id in GLOBALS
                or sub.id in law.functions
                or sub.id in INTRINSICS
                or sub.id in BUILTIN_PROCEDURES
                or sub.id in ("range",)
            ):
                continue
            holder = fn.type_of_name(sub.id) if isinstance(sub, ast.Name) else None
            if holder is not None and holder.is_struct:
                continue
            law.type_of(fn, sub)
