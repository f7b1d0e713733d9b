"""The sweep table (Parquet with pyarrow, and CSV) and the resume journal.

Columns: ``variant``, the varied keys, the derived values, ``status`` (ok, failed, invalid,
excluded), ``error``, the figures (:data:`boomtool.core.sweep.rows.FIGURE_COLUMNS`), then
the check gates as ``gate.<name>`` (measured value) and ``pass.<name>`` (true, false, or empty when
turned off) in the order check reports them, ``scenarios_failed`` and ``scenario_failures``
(the scenario battery's runs that fail a motion gate: how many, and each with its plant and
gates), and ``check_failures``. One row per variant,
sorted by ``variant``.

The journal ``rows.jsonl`` gets one JSON line per finished variant as it arrives (with the
variant's key: a hash of everything that decides its result, and its fitted spec), so an
interrupted sweep resumes (``--resume``) without redoing finished variants.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from boomtool.adapters.io.files import write_atomic
from boomtool.core.errors import BoomtoolError
from boomtool.core.sweep.rows import FIGURE_COLUMNS, table_row

JOURNAL = "rows.jsonl"


def columns(rows: Sequence[Mapping], inputs: Sequence[str], derived: Sequence[str]
            ) -> list[str]:
    """The table's columns in order (see the module doc)."""
    head = ["variant", *inputs, *derived, "status", "error", *FIGURE_COLUMNS]
    extra: dict[str, None] = {}
    for row in rows:
        for key in table_row(row):
            if key not in head and key != "check_failures":
                extra.setdefault(key, None)
    tail = ["check_failures"] if any("check_failures" in r for r in rows) else []
    return head + list(extra) + tail


def _kind(values: Iterable[object]) -> str:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return "bool"
    if present and all(isinstance(v, str) for v in present):
        return "string"
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return "int" if present and all(isinstance(v, int) for v in present) else "float"
    return "string"


def to_arrow(rows: Sequence[Mapping], cols: Sequence[str]):
    """A pyarrow Table of the rows (missing cells null; NaN stays NaN in float columns)."""
    import pyarrow as pa

    types = {"bool": pa.bool_(), "string": pa.string(), "int": pa.int64(), "float": pa.float64()}
    arrays = []
    for c in cols:
        values = [r.get(c) for r in rows]
        kind = _kind(values)
        if kind == "string":
            values = [None if v is None else str(v) for v in values]
        if kind == "float":
            values = [None if v is None else float(v) for v in values]
        arrays.append(pa.array(values, type=types[kind]))
    return pa.Table.from_arrays(arrays, names=list(cols))


def parquet_bytes(rows: Sequence[Mapping], cols: Sequence[str]) -> bytes:
    import pyarrow.parquet as pq

    sink = io.BytesIO()
    pq.write_table(to_arrow(rows, cols), sink, compression="zstd")
    return sink.getvalue()


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def csv_text(rows: Sequence[Mapping], cols: Sequence[str]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(cols)
    for r in rows:
        writer.writerow([_cell(r.get(c)) for c in cols])
    return out.getvalue()


def write_table(out_dir: Path, name: str, rows: Sequence[Mapping], cols: Sequence[str]
                ) -> list[Path]:
    """``name``.parquet and ``name``.csv in ``out_dir``, atomically."""
    paths = [out_dir / f"{name}.parquet", out_dir / f"{name}.csv"]
    write_atomic(paths[0], parquet_bytes(rows, cols))
    write_atomic(paths[1], csv_text(rows, cols))
    return paths


def read_parquet_rows(path: Path) -> list[dict]:
    """The rows of a sweep table written by :func:`write_table` (for tests and tools)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


class Journal:
    """The append-only journal of finished variants (``DIR/rows.jsonl``)."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / JOURNAL

    def load(self) -> dict[str, dict]:
        """Finished rows by variant key; a torn last line (a killed sweep) is ignored."""
        if not self.path.is_file():
            return {}
        out = {}
        try:
            text = self.path.read_text(encoding="utf-8")
        except OSError as exc:
            raise BoomtoolError(f"{self.path}: cannot read: {exc.strerror}") from None
        for line in text.splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and isinstance(row.get("_key"), str):
                out[row["_key"]] = row
        return out

    def start(self, keep: Iterable[Mapping]) -> None:
        """Rewrite the journal with the rows kept (atomically), then append from there."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(self.path, "".join(json.dumps(dict(r)) + "\n" for r in keep))

    def append(self, row: Mapping) -> None:
        try:
            with self.path.open("a", encoding="utf-8") as handle:
                handle.write(json.dumps(dict(row)) + "\n")
                handle.flush()
        except OSError as exc:
            raise BoomtoolError(f"{self.path}: cannot write: {exc.strerror}") from None
