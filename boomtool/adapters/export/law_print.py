"""What the C and the Structured Text printers of the law share: operator precedence, the
parenthesis rule and the law's text.

Parentheses follow MISRA C:2012 rule 12.1 in both languages: an operand that is itself an
operation is parenthesised, except the left operand of the same additive or multiplicative
operator (a chain such as ``a + b - c`` or ``0.5 * a * b``) and a unary operand on the left.
"""

from __future__ import annotations

import ast
from functools import cache
from importlib import resources

from boomtool.core.control.law_source import comment_text
from boomtool.core.errors import ExportError

#: Binding strength: higher binds tighter.
ATOM, UNARY, MUL, ADD, SHIFT, REL, EQ, BAND, BOR, LAND, LOR, COND = (
    100,
    90,
    80,
    70,
    65,
    60,
    55,
    50,
    40,
    30,
    20,
    10,
)

BIN_PREC: dict[type, int] = {
    ast.Mult: MUL,
    ast.Div: MUL,
    ast.Add: ADD,
    ast.Sub: ADD,
    ast.RShift: SHIFT,
    ast.LShift: SHIFT,
    ast.BitAnd: BAND,
    ast.BitOr: BOR,
}
CMP_PREC: dict[type, int] = {
    ast.Lt: REL,
    ast.Gt: REL,
    ast.LtE: REL,
    ast.GtE: REL,
    ast.Eq: EQ,
    ast.NotEq: EQ,
}


def operand(text: str, prec: int, parent: int, left: bool) -> str:
    """``text`` (binding ``prec``) as an operand of an operator binding ``parent``."""
    if prec == ATOM or (left and prec == UNARY):
        return text
    if left and prec == parent and parent in (MUL, ADD):
        return text
    return f"({text})"


@cache
def law_text() -> str:
    """The step description shipped in the package (boomtool/core/control/step.law)."""
    return resources.files("boomtool.core.control").joinpath("step.law").read_text("utf-8")


def comment_lines(doc: str) -> list[str]:
    """A docstring or comment as lines without indentation (blank lines kept)."""
    return [line.strip() for line in doc.strip().splitlines()]


def wrap(
    line: str, operators: tuple[str, ...], limit: int = 100, level: int | None = None
) -> list[str]:
    """``line`` broken into lines of at most ``limit`` characters where it can be: after a
    comma or before one of ``operators`` (each written with its spaces, e.g. " && "), at the
    shallowest parenthesis depth; a continuation lines up after its open parenthesis (or
    four columns in at depth 0, or at ``level``, the column of the line it continues)."""
    stripped = line.lstrip()
    if len(line) <= limit or stripped.startswith(("/*", "* ", "*/", "(*")) or stripped == "*":
        return [line]
    indent = len(line) - len(stripped)
    flat = indent + 4 if level is None else level
    opens: list[int] = []
    best: tuple[int, int, int] | None = None  # (depth, -position, continuation column)
    for i, ch in enumerate(line):
        if ch in "([":
            opens.append(i)
        elif ch in ")]" and opens:
            opens.pop()
        cut = None
        if ch == "," and line[i + 1 : i + 2] == " ":
            cut = i + 2
        elif ch == " " and any(line.startswith(op, i) for op in operators):
            cut = i + 1
        if cut is None or cut > limit or i <= indent:
            continue
        column = opens[-1] + 1 if opens else flat
        key = (len(opens), -cut, column)
        if best is None or key < best:
            best = key
    if best is None:
        return [line]
    cut, column = -best[1], best[2]
    head = line[:cut].rstrip()
    rest = " " * column + line[cut:].lstrip()
    return [head, *wrap(rest, operators, limit, column)]


def wrap_all(lines: list[str], operators: tuple[str, ...]) -> list[str]:
    """:func:`wrap` of every line."""
    return [part for line in lines for part in wrap(line, operators)]


#: A printed expression: its text and how tightly it binds.
Printed = tuple[str, int]


def infix(left: Printed, symbol: str, right: Printed, prec: int, chain: bool = True) -> Printed:
    """``left symbol right`` with the parenthesis rule; chain: the left operand may continue
    a chain of the same operator (arithmetic), not for a comparison."""
    return f"{operand(*left, prec, chain)} {symbol} {operand(*right, prec, False)}", prec


def comparison(node: ast.Compare) -> tuple[type[ast.cmpop], ast.expr, ast.expr]:
    """(operator, left, right) of a single comparison; ExportError for a chain (a < b < c)."""
    if len(node.ops) != 1:
        raise ExportError(f"law line {node.lineno}: one comparison at a time")
    return type(node.ops[0]), node.left, node.comparators[0]


def logical(node: ast.BoolOp, parts: list[Printed], words: tuple[str, str]) -> Printed:
    """``and`` / ``or`` of the printed ``parts`` (words: the dialect's and, or), each operand
    parenthesised unless atomic."""
    prec = LAND if isinstance(node.op, ast.And) else LOR
    word = words[0] if prec == LAND else words[1]
    return word.join(t if p == ATOM else f"({t})" for t, p in parts), prec


def block_comment(texts: list[str], pad: str, opener: str, closer: str) -> list[str]:
    """Comment lines ``texts`` as one block comment of the dialect (``/*``, ``*/`` or
    ``(*``, ``*)``), indented by ``pad``."""
    if not texts:
        return []
    if len(texts) == 1:
        return [f"{pad}{opener} {texts[0]} {closer}"]
    return (
        [f"{pad}{opener} {texts[0]}"]
        + [f"{pad} * {t}" for t in texts[1:-1]]
        + [f"{pad} * {texts[-1]} {closer}"]
    )


INDENT = "    "


class BlockPrinter:
    """What both printers do with a block of statements: runs of bare strings become one
    block comment in the dialect's delimiters (:data:`COMMENT`), every other statement goes to
    :meth:`statement`."""

    COMMENT: tuple[str, str] = ("/*", "*/")

    def statement(self, stmt: ast.stmt, depth: int, out: list[str]) -> None:
        raise NotImplementedError

    def comment(self, texts: list[str], pad: str) -> list[str]:
        return block_comment(texts, pad, *self.COMMENT)

    def block(self, body: list[ast.stmt], depth: int, out: list[str]) -> None:
        pad = INDENT * depth
        pending: list[str] = []
        for stmt in body:
            text = comment_text(stmt)
            if text is not None:
                pending.append(text)
                continue
            out.extend(self.comment(pending, pad))
            pending = []
            self.statement(stmt, depth, out)
        out.extend(self.comment(pending, pad))
