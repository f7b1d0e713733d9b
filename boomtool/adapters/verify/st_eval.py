"""Run generated Structured Text: parse it with blark and execute the parse tree.

An adapter for verification (needs the optional ``blark`` package: ``pip install
'boomtool[st]'``). :func:`load_st` parses the text with blark, transforms it into blark's typed
tree and compiles each POU (FUNCTION, FUNCTION_BLOCK) of the subset the ST export emits into
Python: REAL as numpy float32 (IEEE 754 binary32, each operation rounded as on the PLC), DINT
and BYTE as integers (BYTE masked to 8 bits), BOOL; expressions with IEC precedence (blark's
tree), assignments, IF/ELSIF/ELSE, FOR (step 1, bounds evaluated once), RETURN, arrays with a
bounds check, FUNCTION calls (named or positional inputs), FUNCTION_BLOCK instances called with
named inputs and read through ``instance.output``, and the standard functions SQRT, SIN, COS,
ABS, MIN, MAX, LIMIT, TRUNC, DINT_TO_REAL, SHR. Anything else is refused (ExportError naming
it), so a construct the interpreter does not know cannot pass unnoticed.

Large array literals are slow to parse (blark's Earley parser), so arrays with more than
:data:`SHRINK_OVER` initial values are parsed as a one-element literal and their values read
from the text's literal list directly (numpy float32 of each literal, the PLC's reading).

:func:`serve` answers the C harness's protocol ("L r z", "S ..."/"M ..." steps, "R" reset; see
``templates/c/harness.c.j2``) with the ST function blocks ``PREFIX_schedule`` and
``PREFIX_step``, so :mod:`boomtool.adapters.verify.back_to_back`'s back-to-back checks run unchanged
against the ST: in this process (:class:`StHarness`, what :func:`verify_st_package` uses), or on
stdin and stdout with ``python -m boomtool.adapters.verify.st_eval FILE.st PREFIX``.
"""

from __future__ import annotations

import bisect
import contextlib
import functools
import hashlib
import math
import os
import pickle
import re
import sys
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from boomtool.core.errors import ExportError

if TYPE_CHECKING:
    from boomtool.adapters.export.st import StPackage
    from boomtool.adapters.verify.back_to_back import VerifyReport
    from boomtool.core.spec import BoomSpec

#: Array literals longer than this are read from the text instead of blark's tree.
SHRINK_OVER = 32

_F32 = np.float32
_ARRAY_RE = re.compile(r"(\w+) : ARRAY\[0\.\.(\d+)\] OF (REAL|DINT|BYTE) := \[(.*?)\];", re.S)
_REAL_MAX = 3.4028234663852886e38


def _blark():
    try:
        import blark.parse
        import blark.transform
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ExportError("running Structured Text needs the blark package: pip install "
                          "'boomtool[st]'") from exc
    return blark.parse, blark.transform


def shrink_arrays(text: str) -> tuple[str, dict[str, list[str]]]:
    """``text`` with every array literal of more than :data:`SHRINK_OVER` values replaced by
    its first value, and those arrays' literal tokens by (lower-case) name."""
    big: dict[str, list[str]] = {}

    def cut(m: re.Match) -> str:
        items = [v.strip() for v in m.group(4).replace("\n", " ").split(",")]
        if len(items) <= SHRINK_OVER:
            return m.group(0)
        if len(items) != int(m.group(2)) + 1:
            raise ExportError(f"array {m.group(1)}: {len(items)} values for "
                              f"{int(m.group(2)) + 1} elements")
        big[m.group(1).lower()] = items
        return f"{m.group(1)} : ARRAY[0..{m.group(2)}] OF {m.group(3)} := [{items[0]}];"

    return _ARRAY_RE.sub(cut, text), big


# ---------------------------------------------------------------- parsing, once per skeleton

#: Stands for the identifier prefix in a skeleton (see :func:`skeleton`).
SKELETON_PREFIX = "stpfx"
#: Environment variable naming a folder where skeleton parse trees are kept between processes
#: (unset: in this process only).
PARSE_CACHE_ENV = "BOOMTOOL_ST_PARSE_CACHE"
_DIGITS_RE = re.compile(r"(?<![\w#])\d+(?!#)")
#: Parse trees of skeletons parsed in this process (SHA-256 -> lark tree), the last few.
_TREES: OrderedDict[str, Any] = OrderedDict()
TREES_SIZE = 8


@dataclass(frozen=True)
class Skeleton:
    """A text with the parts that do not change its parse replaced by fixed ones (each comment
    by ``(**)``, every run of digits outside comments and identifiers by
    ``1``, the identifier prefix by :data:`SKELETON_PREFIX`): texts of one template with other
    numbers, names or comments share a skeleton, and blark's parse of it. edits: (start, end
    in the skeleton, start, end in the text) of each replaced code part, in order."""

    text: str
    edits: tuple[tuple[int, int, int, int], ...]

    def original(self, start: int, end: int, source: str) -> str:
        """The text's characters of the skeleton's [start, end)."""
        return source[self._position(start):self._position(end)]

    def _position(self, pos: int) -> int:
        k = bisect.bisect_right([e[0] for e in self.edits], pos) - 1
        if k < 0:
            return pos
        s0, s1, o0, o1 = self.edits[k]
        return o1 + (pos - s1) if pos >= s1 else o0 + (0 if pos == s0 else o1 - o0)


def skeleton(text: str, comments: list[Any], prefix: str | None) -> Skeleton:
    """The :class:`Skeleton` of ``text`` (the processed source blark parses; comments: blark's
    comment tokens of it, from ``blark.util.find_and_clean_comments``)."""
    spans = sorted((int(c.start_pos), int(c.end_pos)) for c in comments
                   if c.type == "MULTI_LINE_COMMENT")
    code_re = [_DIGITS_RE]
    if prefix and f"{SKELETON_PREFIX}_" not in text.lower():
        code_re.insert(0, re.compile(rf"(?<!\w){re.escape(prefix)}_"))
    out: list[str] = []
    edits: list[tuple[int, int, int, int]] = []
    size = 0

    def code(start: int, end: int) -> None:
        nonlocal size
        part = text[start:end]
        found = sorted((m.start(), m.end(), k) for k, rx in enumerate(code_re)
                       for m in rx.finditer(part))
        pos = 0
        for a, b, k in found:
            if a < pos:  # inside an earlier match (digits of a prefix)
                continue
            out.append(part[pos:a])
            size += a - pos
            new = "1" if code_re[k] is _DIGITS_RE else f"{SKELETON_PREFIX}_"
            edits.append((size, size + len(new), start + a, start + b))
            out.append(new)
            size += len(new)
            pos = b
        out.append(part[pos:])
        size += len(part) - pos

    pos = 0
    for a, b in spans:
        code(pos, a)
        out.append("(**)")
        size += 4
        pos = b
    code(pos, len(text))
    return Skeleton("".join(out), tuple(edits))


class _NotTheSame(Exception):
    """A token's own characters do not match its terminal."""


def _restore(tree: Any, skel: Skeleton, source: str, terminals: dict[str, Any]) -> tuple[Any, int]:
    """``tree`` (blark's lark tree of ``skel``) with every token that covers an edit holding
    the source's characters instead, each checked against its terminal's pattern
    (_NotTheSame if one fails); and how many edits the tokens covered."""
    import lark

    starts = [e[0] for e in skel.edits]
    covered = 0

    def token(tok: Any) -> Any:
        nonlocal covered
        a, b = int(tok.start_pos), int(tok.end_pos)
        k = bisect.bisect_left(starts, a)
        n = bisect.bisect_left(starts, b) - k
        if n == 0:
            return tok
        covered += n
        value = skel.original(a, b, source)
        pattern = terminals.get(tok.type)
        if pattern is None or not pattern.fullmatch(value):
            raise _NotTheSame(f"{value!r} is not a {tok.type}")
        return lark.Token.new_borrow_pos(tok.type, value, tok)

    def walk(node: Any) -> Any:
        children = [walk(c) if isinstance(c, lark.Tree) else
                    token(c) if isinstance(c, lark.Token) else c for c in node.children]
        return lark.Tree(node.data, children, node._meta)

    return walk(tree), covered


def _token(*args: Any) -> Any:
    import lark

    return lark.Token(*args)


def _tree_bytes(tree: Any) -> bytes:
    """``tree`` pickled with every token's positions (lark's own pickling of a token keeps
    neither its end nor its end line)."""
    import copyreg
    import io

    import lark

    def token(t: Any) -> tuple:
        return _token, (t.type, t.value, t.start_pos, t.line, t.column, t.end_line,
                        t.end_column, t.end_pos)

    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer)
    pickler.dispatch_table = copyreg.dispatch_table.copy()
    pickler.dispatch_table[lark.Token] = token
    pickler.dump(tree)
    return buffer.getvalue()


def _skeleton_tree(skel: Skeleton) -> Any:
    """blark's lark tree of a skeleton: from this process's memo, the folder named by
    :data:`PARSE_CACHE_ENV`, or parsed (None on a syntax error)."""
    import blark

    key = hashlib.sha256(f"{blark.__version__}\0{skel.text}".encode()).hexdigest()
    if key in _TREES:
        _TREES.move_to_end(key)
        return _TREES[key]
    folder = os.environ.get(PARSE_CACHE_ENV)
    stored = Path(folder) / f"{key}.tree.pickle" if folder else None
    tree = _stored_tree(stored) if stored is not None else None
    if tree is None:
        result = _parse_source(skel.text)
        if result.exception is not None:
            return None
        tree = result.tree
        if stored is not None:
            _store_tree(stored, tree)
    _TREES[key] = tree
    while len(_TREES) > TREES_SIZE:
        _TREES.popitem(last=False)
    return tree


def _stored_tree(stored: Path) -> Any:
    """The tree kept in the cache file ``stored``, or None if there is none or it cannot be
    read (a damaged or foreign file is a miss: the skeleton is parsed again and rewritten)."""
    import lark

    try:
        tree = pickle.loads(stored.read_bytes())
    except Exception:  # any unreadable entry is only a miss
        return None
    return tree if isinstance(tree, lark.Tree) else None


def _store_tree(stored: Path, tree: Any) -> None:
    """Keep ``tree`` in the cache file ``stored``, atomically (processes may share the folder);
    a folder that cannot be written only loses the cache."""
    part = stored.with_suffix(f".{os.getpid()}.part")
    try:
        stored.parent.mkdir(parents=True, exist_ok=True)
        part.write_bytes(_tree_bytes(tree))
        os.replace(part, stored)
    except OSError:
        with contextlib.suppress(OSError):
            part.unlink()


def _parse_source(text: str) -> Any:
    """blark's ParseResult of ``text`` (its parse: the slow part)."""
    parse, _ = _blark()
    return parse.parse_source_code(text)


@functools.lru_cache(maxsize=1)
def _terminals() -> dict[str, re.Pattern]:
    """Each terminal of blark's grammar: its pattern, compiled."""
    parse, _ = _blark()
    return {t.name: re.compile(t.pattern.to_regexp()) for t in parse.get_parser().terminals}


def parse_text(text: str, prefix: str | None = None, direct: bool = False) -> Any:
    """blark's ParseResult of ``text`` (ExportError on a syntax error). By default through the
    text's :class:`Skeleton`: blark parses the skeleton (once per process, or per cache folder)
    and each token covering a replaced part gets the text's characters back, checked against
    its terminal's pattern (if one fails, blark parses the text itself): the tree blark gives
    for the text itself (a parse tree depends on
    tokens' kinds, not their characters; tests/test_export_st_step.py compares the two).
    direct: blark parses the text itself."""
    if direct:
        result = _parse_source(text)
        if result.exception is not None:
            raise ExportError(f"blark cannot parse the Structured Text: {result.exception}")
        return result
    terminals = _terminals()  # blark is there
    import blark.parse
    import blark.util

    comments, processed = blark.util.find_and_clean_comments(text)
    skel = skeleton(processed, comments, prefix)
    tree = _skeleton_tree(skel)
    if tree is None:  # the text's own parse reports the error where it is
        return parse_text(text, direct=True)
    try:
        tree, covered = _restore(tree, skel, processed, terminals)
    except _NotTheSame:  # the text's own parse decides
        return parse_text(text, direct=True)
    if covered != len(skel.edits):  # a replaced part outside every token: not the same parse
        return parse_text(text, direct=True)
    return blark.parse.ParseResult(source_code=text, item=None,
                                   processed_source_code=processed, comments=comments, tree=tree)


# ---------------------------------------------------------------- run-time helpers


def _index(i: int, size: int) -> int:
    if not 0 <= i < size:
        raise ExportError(f"Structured Text array index {i} outside [0, {size - 1}]")
    return i


def _index_error(i: int, size: int) -> int:
    raise ExportError(f"Structured Text array index {i} outside [0, {size - 1}]")


def _trunc(x: Any) -> int:
    value = float(x)
    if not math.isfinite(value) or abs(value) >= 2.0**31:
        raise ExportError(f"TRUNC({value!r}) overflows DINT")
    return math.trunc(value)


def _min(a: Any, b: Any) -> Any:
    return a if a < b else b


def _max(a: Any, b: Any) -> Any:
    return a if a >= b else b


def _limit(lo: Any, x: Any, hi: Any) -> Any:
    out = lo if x < lo else x
    return hi if out > hi else out


def _idiv(a: int, b: int) -> int:
    if b == 0:
        raise ExportError("Structured Text integer division by zero")
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


_RUNTIME = {"_F32": _F32, "_ix": _index, "_ixe": _index_error, "_trunc": _trunc, "_min": _min,
            "_max": _max, "_limit": _limit, "_idiv": _idiv, "_np": np, "_sqrt": np.sqrt,
            "_sin": np.sin, "_cos": np.cos}

#: Standard function: (python template, result type or None for "the first argument's").
_STANDARD = {"SQRT": ("_np.sqrt({0})", "REAL"), "SIN": ("_np.sin({0})", "REAL"),
             "COS": ("_np.cos({0})", "REAL"), "ABS": ("abs({0})", None),
             "MIN": ("_min({0}, {1})", None), "MAX": ("_max({0}, {1})", None),
             "LIMIT": ("_limit({0}, {1}, {2})", None), "TRUNC": ("_trunc({0})", "DINT"),
             "DINT_TO_REAL": ("_F32({0})", "REAL"), "SHR": ("({0} >> {1})", None)}
_INT_TYPES = {"DINT": (-2**31, 2**31 - 1), "INT": (-2**15, 2**15 - 1), "BYTE": (0, 255)}
#: The fast code's spelling of the standard functions it does not inline (the same numpy
#: ufuncs, bound once).
_FAST_STANDARD = {"SQRT": "_sqrt({0})", "SIN": "_sin({0})", "COS": "_cos({0})"}
_NAME_RE = re.compile(r"[A-Za-z_]\w*\Z")
_INT_RE = re.compile(r"-?\d+\Z")


# ---------------------------------------------------------------- compiler


@dataclass
class Var:
    """A declared variable: type name (REAL, DINT, BYTE, BOOL or a POU), array size or None,
    initial value (Python), kind (input, output, var, constant)."""

    name: str
    type: str
    size: int | None
    init: Any
    kind: str


@dataclass
class Pou:
    name: str
    kind: str  # "function" or "function_block"
    vars: dict[str, Var] = field(default_factory=dict)
    inputs: list[str] = field(default_factory=list)
    return_type: str | None = None
    body: Any = None


def _name(token: Any) -> str:
    return str(token).lower()


#: Where the fast code of a function block writes its assigned variables back to the instance.
_WRITE_BACK = "# write back"


def _assigns(block: Any, name: str) -> bool:
    """Whether a statement list (blark's tree) assigns the whole variable ``name`` anywhere,
    nested statements included (FOR control variables count)."""
    for st in (list(block.statements) if block is not None else []):
        kind = type(st).__name__
        if kind == "AssignmentStatement":
            if any(type(v).__name__ == "SimpleVariable" and _name(v.name) == name
                   for v in st.variables):
                return True
        elif kind == "IfStatement":
            blocks = [st.statements, *(b.statements for b in st.else_ifs)]
            if st.else_clause is not None:
                blocks.append(st.else_clause.statements)
            if any(_assigns(b, name) for b in blocks):
                return True
        elif kind == "ForStatement" and (
                (type(st.control).__name__ == "SimpleVariable"
                 and _name(st.control.name) == name) or _assigns(st.statements, name)):
            return True
    return False


class _Compiler:
    """Compiles the blark tree of a source file into Python classes and functions.

    fast (the default): the same operations on the same numpy float32 scalars in the same
    order, in leaner Python: a function block's variables are locals within a call (read from
    the instance on entry, those it assigns written back on exit), no run-time bounds check
    where the index is a literal or the control variable of a FOR with literal bounds inside
    the array (and not assigned in the loop), the check inlined where the index is a name,
    MIN and MAX inlined, conditions without ``bool()`` (a BOOL variable still holds a Python
    bool). fast=False: the plain translation (each access through the instance, each index
    through a checking call), kept to prove the two give the same bits
    (tests/test_export_st_step.py)."""

    def __init__(self, source: Any, big: dict[str, list[str]], fast: bool = True):
        self.fast = fast
        self.big = big
        self.pous: dict[str, Pou] = {}
        self.consts: dict[str, Any] = {}
        #: per POU while compiling (fast code): variables read or written, scalars written,
        #: FOR control variables with literal bounds {name: (first, last)}, temporaries made
        self._used: set[str] = set()
        self._assigned: set[str] = set()
        self._safe: dict[str, tuple[int, int]] = {}
        self._temps = 0
        for item in source.items:
            kind = type(item).__name__
            if kind not in ("Function", "FunctionBlock"):
                raise ExportError(f"Structured Text: {kind} is outside the evaluated subset")
            pou = Pou(_name(item.name), "function" if kind == "Function" else "function_block")
            if kind == "Function":
                pou.return_type = str(item.return_type).upper()
            for block in item.declarations:
                self._declare(pou, block)
            pou.body = item.body
            if pou.name in self.pous:
                raise ExportError(f"Structured Text: {pou.name} declared twice")
            self.pous[pou.name] = pou

    # -- declarations

    def _literal(self, node: Any, type_name: str) -> Any:
        kind = type(node).__name__
        if kind == "UnaryOperation" and str(node.op) == "-":
            return -self._literal(node.expr, type_name)
        if kind == "Real" or (kind == "Integer" and type_name == "REAL"):
            return _F32(str(node.value))
        if kind == "Integer":
            return int(str(node.value))
        if kind == "Boolean":
            return str(node.value).upper() == "TRUE"
        raise ExportError(f"Structured Text: initial value {kind} is outside the subset")

    def _elements(self, init: Any, type_name: str) -> list[Any]:
        out: list[Any] = []
        for element in init.elements:
            if element.count is not None:
                raise ExportError("Structured Text: repeated array initialisers are outside "
                                  "the subset")
            inner = element.element
            if type(inner).__name__ == "ArrayInitialization":
                out.extend(self._elements(inner, type_name))
            else:
                out.append(self._literal(inner, type_name))
        return out

    def _default(self, type_name: str) -> Any:
        if type_name == "REAL":
            return _F32(0.0)
        if type_name == "BOOL":
            return False
        if type_name in _INT_TYPES:
            return 0
        return None  # a function block instance

    def _declare(self, pou: Pou, block: Any) -> None:
        kind = {"InputDeclarations": "input", "OutputDeclarations": "output"}.get(
            type(block).__name__, "var")
        if getattr(block, "attrs", None) is not None and "constant" in str(block.attrs).lower():
            kind = "constant"
        for item in block.items:
            item_kind = type(item).__name__
            names = [_name(v.variable.name) for v in item.variables]
            init = item.init
            if item_kind == "ArrayVariableInitDeclaration":
                spec = init.spec
                if len(spec.subranges) != 1:
                    raise ExportError("Structured Text: multi-dimensional arrays are outside "
                                      "the subset")
                sub = spec.subranges[0]
                if int(str(sub.start.value)) != 0:
                    raise ExportError("Structured Text: arrays must start at index 0")
                size = int(str(sub.stop.value)) + 1
                type_name = str(spec.type.type_name).upper()
                values = [self._default(type_name)] * size
                for name in names:
                    if name in self.big:
                        values = [_F32(v) if type_name == "REAL" else int(v)
                                  for v in self.big[name]]
                    elif init.value is not None:
                        given = self._elements(init.value, type_name)
                        if len(given) > size:
                            raise ExportError(f"Structured Text: {name} has {len(given)} "
                                              f"initial values for {size} elements")
                        values = given + values[len(given):]
                    self._add(pou, Var(name, type_name, size, list(values), kind))
            elif item_kind == "VariableOneInitDeclaration":
                type_name = str(init.spec.type).upper()
                if type_name not in ("REAL", "BOOL", *_INT_TYPES):
                    type_name = _name(init.spec.type)  # a function block type
                value = (self._default(type_name) if init.value is None
                         else self._literal(init.value, type_name))
                for name in names:
                    self._add(pou, Var(name, type_name, None, value, kind))
            else:
                raise ExportError(f"Structured Text: declaration {item_kind} is outside the "
                                  f"subset")

    def _add(self, pou: Pou, var: Var) -> None:
        if var.name in pou.vars or var.name == pou.name:
            raise ExportError(f"Structured Text: {pou.name}.{var.name} declared twice "
                              f"(identifiers are case-insensitive)")
        pou.vars[var.name] = var
        if var.kind == "input":
            pou.inputs.append(var.name)

    # -- expressions: (python text, type name)

    def _ref(self, pou: Pou, name: str) -> tuple[str, Var]:
        if pou.kind == "function" and name == pou.name:
            return "_ret", Var(name, pou.return_type or "REAL", None, None, "var")
        var = pou.vars.get(name)
        if var is None:
            raise ExportError(f"Structured Text: {name!r} is not declared in {pou.name}")
        if var.kind == "constant" and var.size is None:
            key = f"K_{pou.name}_{name}"
            self.consts[key] = var.init
            return key, var
        if pou.kind == "function_block" and not self.fast:
            return f"s.v_{name}", var
        self._used.add(name)
        return f"v_{name}", var

    def _variable(self, pou: Pou, node: Any) -> tuple[str, str, Var | None]:
        """(python text, type, the declared variable if a whole variable)."""
        kind = type(node).__name__
        if kind == "SimpleVariable":
            text, var = self._ref(pou, _name(node.name))
            return text, var.type if var.size is None else "ARRAY", var
        if kind == "MultiElementVariable" and len(node.elements) == 1:
            base, var = self._ref(pou, _name(node.name.name))
            element = node.elements[0]
            ekind = type(element).__name__
            if ekind == "SubscriptList" and var.size is not None:
                if len(element.subscripts) != 1:
                    raise ExportError("Structured Text: one subscript per array")
                index, itype = self._expr(pou, element.subscripts[0])
                if itype not in _INT_TYPES:
                    raise ExportError(f"Structured Text: array index of type {itype}")
                return f"{base}[{self._checked(element.subscripts[0], index, var.size)}]", \
                    var.type, None
            if ekind == "FieldSelector" and var.type in self.pous:
                fb = self.pous[var.type]
                fname = _name(element.field.name)
                fvar = fb.vars.get(fname)
                if fvar is None or fvar.kind != "output":
                    raise ExportError(f"Structured Text: {var.type}.{fname} is not an output")
                return f"{base}.v_{fname}", fvar.type, None
        raise ExportError(f"Structured Text: variable form {kind} is outside the subset")

    def _checked(self, node: Any, index: str, size: int) -> str:
        """Python text of a bounds-checked index (ExportError outside [0, size - 1])."""
        if self.fast:
            if _INT_RE.match(index) and 0 <= int(index) < size:
                return index
            first, last = self._range(node)
            if first >= 0 and last < size:
                return index
            if _NAME_RE.match(index):
                return f"{index} if 0 <= {index} < {size} else _ixe({index}, {size})"
        return f"_ix({index}, {size})"

    def _range(self, node: Any) -> tuple[int, int]:
        """The values an index expression takes: a FOR control variable with literal bounds
        (not assigned in the loop), plus or minus an integer literal; (-1, -1) if unknown."""
        kind = type(node).__name__
        if kind == "SimpleVariable":
            return self._safe.get(_name(node.name), (-1, -1))
        if kind == "BinaryOperation" and str(node.op) in ("+", "-") and \
                type(node.right).__name__ == "Integer":
            first, last = self._range(node.left)
            step = int(str(node.right.value)) * (1 if str(node.op) == "+" else -1)
            if first >= 0:
                return first + step, last + step
        return -1, -1

    def _const(self, value: Any) -> str:
        key = f"C{len(self.consts)}"
        self.consts[key] = value
        return key

    def _expr(self, pou: Pou, node: Any) -> tuple[str, str]:
        kind = type(node).__name__
        if kind == "Real":
            return self._const(_F32(str(node.value))), "REAL"
        if kind == "Integer":
            return str(int(str(node.value))), "DINT"
        if kind == "Boolean":
            return ("True" if str(node.value).upper() == "TRUE" else "False"), "BOOL"
        if kind in ("SimpleVariable", "MultiElementVariable"):
            text, type_name, _ = self._variable(pou, node)
            return text, type_name
        if kind == "ParenthesizedExpression":
            text, type_name = self._expr(pou, node.expr)
            return f"({text})", type_name
        if kind == "UnaryOperation":
            text, type_name = self._expr(pou, node.expr)
            op = str(node.op).upper()
            if op == "-":
                return f"(-{text})", type_name
            if op == "NOT":
                if type_name == "BOOL":
                    return f"(not {text})", "BOOL"
                if type_name == "BYTE":
                    return f"(~{text} & 255)", "BYTE"
            raise ExportError(f"Structured Text: unary {op} on {type_name}")
        if kind == "BinaryOperation":
            return self._binary(pou, node)
        if kind == "FunctionCall":
            return self._call(pou, node)
        raise ExportError(f"Structured Text: expression {kind} is outside the subset")

    def _binary(self, pou: Pou, node: Any) -> tuple[str, str]:
        left, lt = self._expr(pou, node.left)
        right, rt = self._expr(pou, node.right)
        op = str(node.op).upper()
        if op in ("AND", "OR", "XOR", "&"):
            if lt == rt == "BOOL":
                py = {"AND": "and", "&": "and", "OR": "or", "XOR": "!="}[op]
                if self.fast and py != "!=":  # the truth value is all a condition needs
                    return f"({left} {py} {right})", "BOOL"
                return f"(bool({left}) {py} bool({right}))", "BOOL"
            if lt in _INT_TYPES and rt in _INT_TYPES:
                py = {"AND": "&", "&": "&", "OR": "|", "XOR": "^"}[op]
                return f"({left} {py} {right})", lt if lt == rt else "DINT"
            raise ExportError(f"Structured Text: {op} on {lt} and {rt}")
        if lt != rt and not (lt in _INT_TYPES and rt in _INT_TYPES):
            raise ExportError(f"Structured Text: {op} mixes {lt} and {rt} (no implicit "
                              f"conversion)")
        if op in ("=", "<>", "<", ">", "<=", ">="):
            py = {"=": "==", "<>": "!="}.get(op, op)
            if self.fast:
                return f"({left} {py} {right})", "BOOL"
            return f"bool({left} {py} {right})", "BOOL"
        if op in ("+", "-", "*"):
            return f"({left} {op} {right})", lt
        if op == "/":
            if lt == "REAL":
                return f"({left} / {right})", "REAL"
            if self.fast and _NAME_RE.match(left) and _INT_RE.match(right) and int(right) > 0:
                return f"({left} // {right} if {left} >= 0 else -(-{left} // {right}))", lt
            return f"_idiv({left}, {right})", lt
        if op == "MOD" and lt in _INT_TYPES:
            return f"({left} % {right})", lt
        raise ExportError(f"Structured Text: operator {op} is outside the subset")

    def _call(self, pou: Pou, node: Any) -> tuple[str, str]:
        name = _name(node.name.name)
        params = node.parameters or []
        if name.upper() in _STANDARD:
            template, result = _STANDARD[name.upper()]
            if any(getattr(p, "name", None) is not None for p in params):
                raise ExportError(f"Structured Text: {name.upper()} with named inputs")
            args = [self._expr(pou, p.value) for p in params]
            if template.count("{") != len(args):
                raise ExportError(f"Structured Text: {name.upper()} takes "
                                  f"{template.count('{')} inputs, not {len(args)}")
            if self.fast and name.upper() in ("MIN", "MAX"):  # _min, _max inlined
                a, b = self._temp(), self._temp()
                py = "<" if name.upper() == "MIN" else ">="
                return (f"({a} if ({a} := {args[0][0]}) {py} ({b} := {args[1][0]}) else {b})",
                        result or args[0][1])
            if self.fast:
                template = _FAST_STANDARD.get(name.upper(), template)
            return template.format(*(a for a, _ in args)), result or args[0][1]
        callee = self.pous.get(name)
        if callee is None or callee.kind != "function":
            raise ExportError(f"Structured Text: unknown function {name!r}")
        values: dict[str, str] = {}
        for k, p in enumerate(params):
            if type(p).__name__ != "InputParameterAssignment":
                raise ExportError(f"Structured Text: {name}: only input parameters")
            target = callee.inputs[k] if p.name is None else _name(p.name.name)
            if target not in callee.inputs:
                raise ExportError(f"Structured Text: {name} has no input {target!r}")
            values[target] = self._convert(self._expr(pou, p.value), callee.vars[target].type)
        listed = ", ".join(values.get(i, "None") for i in callee.inputs)
        return f"f_{name}({listed})", callee.return_type or "REAL"

    def _temp(self) -> str:
        self._temps += 1
        return f"_t{self._temps}"

    def _convert(self, value: tuple[str, str], target: str) -> str:
        text, type_name = value
        if self.fast and target in _INT_TYPES and _INT_RE.match(text):
            lo, hi = _INT_TYPES[target]
            if target == "BYTE" or lo <= int(text) <= hi:
                return str(int(text) & 255 if target == "BYTE" else int(text))
        if self.fast and target == "BOOL" and type_name == "BOOL" and not (
                text in ("True", "False") or text.startswith("(not ") or _NAME_RE.match(text)):
            return f"bool({text})"  # a BOOL variable holds a Python bool
        if target == "REAL":
            if type_name != "REAL":
                raise ExportError(f"Structured Text: {type_name} assigned to REAL (no implicit "
                                  f"conversion)")
            return text
        if target == "BYTE":
            return f"({text} & 255)"
        if target in _INT_TYPES and type_name not in _INT_TYPES:
            raise ExportError(f"Structured Text: {type_name} assigned to {target}")
        if target == "BOOL" and type_name != "BOOL":
            raise ExportError(f"Structured Text: {type_name} assigned to BOOL")
        return text

    # -- statements

    def _statements(self, pou: Pou, block: Any, depth: int, out: list[str]) -> None:
        pad = "    " * depth
        statements = list(block.statements) if block is not None else []
        if not statements:
            out.append(pad + "pass")
        for st in statements:
            kind = type(st).__name__
            if kind == "AssignmentStatement":
                if len(st.variables) != 1:
                    raise ExportError("Structured Text: chained assignments are outside the "
                                      "subset")
                target, ttype, var = self._variable(pou, st.variables[0])
                if ttype == "ARRAY" or (var is not None and var.kind == "constant"):
                    raise ExportError(f"Structured Text: assignment to {target}")
                value = self._convert(self._expr(pou, st.expression), ttype)
                out.append(f"{pad}{target} = {value}")
                if var is not None:
                    self._assigned.add(var.name)
            elif kind == "IfStatement":
                cond, ctype = self._expr(pou, st.if_expression)
                self._need_bool(ctype)
                out.append(f"{pad}if {cond}:")
                self._statements(pou, st.statements, depth + 1, out)
                for branch in st.else_ifs:
                    cond, ctype = self._expr(pou, branch.if_expression)
                    self._need_bool(ctype)
                    out.append(f"{pad}elif {cond}:")
                    self._statements(pou, branch.statements, depth + 1, out)
                if st.else_clause is not None:
                    out.append(f"{pad}else:")
                    self._statements(pou, st.else_clause.statements, depth + 1, out)
            elif kind == "ForStatement":
                if st.step is not None:
                    raise ExportError("Structured Text: FOR ... BY is outside the subset")
                control, ctype, cvar = self._variable(pou, st.control)
                start, t1 = self._expr(pou, st.from_)
                stop, t2 = self._expr(pou, st.to)
                if not (ctype in _INT_TYPES and t1 in _INT_TYPES and t2 in _INT_TYPES):
                    raise ExportError("Structured Text: FOR needs integer bounds")
                if not (self.fast and cvar is not None and _NAME_RE.match(control)):
                    loop = f"_i{depth}"
                    out.append(f"{pad}for {loop} in range({start}, ({stop}) + 1):")
                    out.append(f"{pad}    {control} = {loop}")
                    self._statements(pou, st.statements, depth + 1, out)
                    continue
                # the Python loop binds the control variable as the loop above assigns it
                self._assigned.add(cvar.name)
                out.append(f"{pad}for {control} in range({start}, ({stop}) + 1):")
                before = self._safe.pop(cvar.name, None)
                if _INT_RE.match(start) and _INT_RE.match(stop) and not _assigns(
                        st.statements, cvar.name):
                    self._safe[cvar.name] = (int(start), int(stop))
                self._statements(pou, st.statements, depth + 1, out)
                self._safe.pop(cvar.name, None)
                if before is not None:
                    self._safe[cvar.name] = before
            elif kind == "ReturnStatement":
                if self.fast and pou.kind == "function_block":
                    out.append(pad + _WRITE_BACK)
                out.append(pad + ("return _ret" if pou.kind == "function" else "return"))
            elif kind == "FunctionCallStatement":
                out.append(pad + self._invoke(pou, st))
            else:
                raise ExportError(f"Structured Text: statement {kind} is outside the subset")

    @staticmethod
    def _need_bool(type_name: str) -> None:
        if type_name != "BOOL":
            raise ExportError(f"Structured Text: a condition of type {type_name}")

    def _invoke(self, pou: Pou, st: Any) -> str:
        inst, _, var = self._variable(pou, st.name)
        if var is None or var.type not in self.pous or \
                self.pous[var.type].kind != "function_block":
            text, _ = self._call(pou, st)  # a function call as a statement
            return text
        fb = self.pous[var.type]
        lines = []
        for p in st.parameters or []:
            if type(p).__name__ != "InputParameterAssignment" or p.name is None:
                raise ExportError(f"Structured Text: call {inst} with named inputs only")
            target = _name(p.name.name)
            if target not in fb.inputs:
                raise ExportError(f"Structured Text: {fb.name} has no input {target!r}")
            value = self._convert(self._expr(pou, p.value), fb.vars[target].type)
            lines.append(f"{inst}.v_{target} = {value}")
        lines.append(f"{inst}()")
        return "; ".join(lines)

    # -- POUs

    def _fast_body(self, pou: Pou) -> list[str]:
        """The fast code of a function block's call: its variables read into locals, the body,
        the assigned scalars written back (at each RETURN and at the end)."""
        self._used, self._assigned, self._safe = set(), set(), {}
        body: list[str] = []
        self._statements(pou, pou.body, 2, body)
        body.append("        " + _WRITE_BACK)
        back = sorted(n for n in self._assigned if pou.vars[n].size is None)
        lines = [f"        v_{n} = s.v_{n}" for n in sorted(self._used)]
        for line in body:
            if line.strip() == _WRITE_BACK:
                pad = line[:len(line) - len(line.lstrip())]
                lines.extend(f"{pad}s.v_{n} = v_{n}" for n in back)
            else:
                lines.append(line)
        return lines

    def python(self) -> str:
        out: list[str] = []
        for pou in self.pous.values():
            if pou.kind == "function":
                args = ", ".join(f"v_{i}" for i in pou.inputs)
                out.append(f"def f_{pou.name}({args}):")
                out.append(f"    _ret = {self._const(self._default(pou.return_type or 'REAL'))}")
                for var in pou.vars.values():
                    if var.kind not in ("input", "constant") or var.size is not None:
                        out.append(f"    v_{var.name} = {self._const(var.init)}"
                                   + ("[:]" if var.size is not None else ""))
                self._statements(pou, pou.body, 1, out)
                out.append("    return _ret")
            else:
                out.append(f"class FB_{pou.name}:")
                out.append("    def __init__(s):")
                for var in pou.vars.values():
                    if var.type in self.pous:
                        out.append(f"        s.v_{var.name} = FB_{var.type}()")
                    elif var.kind != "constant" or var.size is not None:
                        out.append(f"        s.v_{var.name} = {self._const(var.init)}"
                                   + ("[:]" if var.size is not None else ""))
                out.append("        pass")
                out.append("    def __call__(s):")
                if self.fast:
                    out.extend(self._fast_body(pou))
                else:
                    self._statements(pou, pou.body, 2, out)
            out.append("")
        return "\n".join(out)


@dataclass(frozen=True)
class StProgram:
    """Compiled ST: ``new(fb)`` gives a fresh function block instance (attributes ``v_<name>``
    in lower case; call it to run one cycle); ``function(name)`` a FUNCTION."""

    namespace: dict
    source: str
    #: blark's ParseResult of the (shrunk) text; None when the program came from the cache
    parsed: Any = None

    def new(self, fb: str) -> Any:
        return self.namespace[f"FB_{fb.lower()}"]()

    def function(self, name: str) -> Any:
        return self.namespace[f"f_{name.lower()}"]


#: Texts compiled in this process: SHA-256 -> (blark's ParseResult or None, {fast: (python
#: source, constants)}), the most recently used last; at most :data:`MEMO_SIZE` kept.
_MEMO: OrderedDict[str, tuple[Any, dict[bool, tuple[str, dict]]]] = OrderedDict()
MEMO_SIZE = 4


def load_st(text: str, cache: Path | None = None, fast: bool = True,
            prefix: str | None = None) -> StProgram:
    """Parse ``text`` with blark (ExportError on a syntax error) and compile it. A text
    compiled before in this process is not parsed again (the last :data:`MEMO_SIZE` texts, by
    SHA-256; each call still gets a fresh namespace). cache: a folder of this process's own
    making where the compiled program of a text is kept (by the text's SHA-256), so the
    harness's later runs (other processes) skip blark's slow parse. fast: the compiler's lean
    code (False: its plain translation, the same results; see :class:`_Compiler`). prefix:
    the export's identifier prefix, if known (texts of other booms then share a skeleton:
    :func:`parse_text`)."""
    key = hashlib.sha256(text.encode("utf-8")).hexdigest()
    stored = None if cache is None else Path(cache) / f"{key}{'' if fast else '-plain'}.pickle"
    result, compiled = _MEMO.get(key, (None, {}))
    if key in _MEMO:
        _MEMO.move_to_end(key)
    if fast not in compiled and stored is not None and stored.is_file():
        compiled[fast] = pickle.loads(stored.read_bytes())
    if fast not in compiled:
        if result is None:
            result = parse_text(shrink_arrays(text)[0], prefix)
        compiler = _Compiler(result.transform(), shrink_arrays(text)[1], fast)
        compiled[fast] = (compiler.python(), compiler.consts)
    source, consts = compiled[fast]
    if stored is not None and not stored.is_file():
        stored.write_bytes(pickle.dumps((source, consts)))
    _MEMO[key] = (result, compiled)
    while len(_MEMO) > MEMO_SIZE:
        _MEMO.popitem(last=False)
    namespace = dict(_RUNTIME)
    namespace.update(consts)
    exec(compile(source, "<structured text>", "exec"), namespace)
    return StProgram(namespace, source, result)


# ---------------------------------------------------------------- the C harness's protocol


def _fmt(x: Any) -> str:
    v = float(x)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.9g}"


def serve(program: StProgram, prefix: str, lines: Any, write: Any) -> None:
    """Answer harness lines ("L r z", "S"/"M" + 9 numbers, "R") with the ST function blocks
    ``<prefix>_schedule`` and ``<prefix>_step``, in the C harness's output format."""
    lookup = program.new(f"{prefix}_schedule")
    has_step = f"FB_{prefix}_step".lower() in {k.lower() for k in program.namespace}
    step = program.new(f"{prefix}_step") if has_step else None
    pending_reset = False
    with np.errstate(all="ignore"):
        for raw in lines:
            parts = raw.split()
            if not parts:
                continue
            kind = parts[0]
            if kind == "L":
                lookup.v_r, lookup.v_z = _F32(parts[1]), _F32(parts[2])
                lookup()
                write(f"{_fmt(lookup.v_d3)} {_fmt(lookup.v_d3_dr)} {_fmt(lookup.v_d3_dz)} "
                      f"{lookup.v_flags}\n")
            elif kind == "R" and step is not None:
                pending_reset = True
                write("ok\n")
            elif kind in ("S", "M") and step is not None:
                values = [_F32(v) for v in parts[1:8]]
                step.v_q = values[:4]
                step.v_r_dot, step.v_z_dot, step.v_slew_rate = values[4:7]
                step.v_couple_slew = int(parts[8]) != 0
                step.v_dt = _F32(parts[9])
                step.v_use_memory = kind == "M"
                step.v_reset = kind == "M" and pending_reset
                if kind == "M":
                    pending_reset = False
                step()
                sp = step.v_speed
                write(" ".join(_fmt(v) for v in (*sp, step.v_scale, step.v_d3_schedule))
                      + f" {step.v_saturated} {step.v_blocked} {step.v_flags}\n")
            else:
                raise ExportError(f"the ST harness does not understand {raw.strip()!r}")


def main(argv: list[str] | None = None) -> int:
    """``python -m boomtool.adapters.verify.st_eval FILE.st PREFIX [CACHE]``: the harness on
    stdin/stdout (CACHE: see :func:`load_st`)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (2, 3):
        sys.stderr.write("usage: python -m boomtool.adapters.verify.st_eval FILE.st PREFIX "
                         "[CACHE]\n")
        return 2
    with open(args[0], encoding="utf-8") as handle:
        text = handle.read()
    try:
        program = load_st(text, Path(args[2]) if len(args) == 3 else None)
        serve(program, args[1], sys.stdin, sys.stdout.write)
    except ExportError as exc:
        sys.stderr.write(f"{exc}\n")
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover - run by the verification as a subprocess
    sys.exit(main())


# ---------------------------------------------------------------- back to back


@dataclass(frozen=True)
class StHarness:
    """The ST in place of the compiled C harness, in this process:
    :func:`boomtool.adapters.verify.back_to_back.run_harness` calls it with the harness lines and
    gets the answer lines, as :func:`main` would write them (each run on fresh instances of
    the program, as a new harness process; the text is parsed once: :func:`load_st`)."""

    text: str
    prefix: str
    name: str = "st_harness"

    def __call__(self, lines: list[str]) -> list[str]:
        out: list[str] = []
        try:
            serve(load_st(self.text, prefix=self.prefix), self.prefix, lines, out.append)
        except ExportError as exc:
            raise ExportError(f"the verification harness {self.name} failed: {exc}") from exc
        return "".join(out).splitlines()


def verify_st_package(spec: BoomSpec, pkg: StPackage, out_dir: Path) -> VerifyReport:
    """Run the written ``<prefix>.st`` (blark + this interpreter, REAL as float32) through the
    C export's back-to-back checks (:mod:`boomtool.adapters.verify.back_to_back`): the lookup
    on 10,000 random and edge points against the numpy float32 twin and the exact schedule, and
    the control step along the spec's standard cycles and 2,000 random states (and, with
    acceleration limits, with memory along the cycles and 6 random command sequences) against
    the Python step on the same tables, with the C's tolerances."""
    import blark

    from boomtool.adapters.verify import back_to_back as verify

    report = verify.VerifyReport(compiler=f"blark {blark.__version__} + "
                                          f"boomtool.adapters.verify.st_eval "
                                          f"(REAL as numpy float32)")
    text = (Path(out_dir) / f"{pkg.prefix}.st").read_text(encoding="utf-8")
    exe = StHarness(text, pkg.prefix)
    report.checks.extend(verify.verify_lookup(exe, spec, pkg))  # type: ignore[arg-type]
    report.checks.extend(verify.verify_cycles(exe, spec, pkg))  # type: ignore[arg-type]
    for check in report.checks:  # the checks are named for the C: this is the ST
        check.name = check.name.replace("C vs", "ST vs").replace("C acceleration",
                                                                 "ST acceleration")
    return report
