"""Reading and atomically writing files, with errors that name the file."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from boomtool.errors import NO_VALUE, BoomtoolError, Problem, SpecError

#: Specs (YAML, URDF, criteria files) larger than this are refused before parsing [bytes]
#: (4 MiB: a 256 x 256 table schedule is about 0.7 MB; parsing 4 MiB takes a few seconds).
MAX_SPEC_BYTES = 4 * 1024 * 1024


def read_text(path: Path) -> str:
    """The text of a spec file; SpecError if missing, not a regular file (a directory, FIFO,
    device such as /dev/zero), unreadable, empty, larger than MAX_SPEC_BYTES or not UTF-8.
    Never blocks on a FIFO and never reads more than MAX_SPEC_BYTES + 1 bytes."""
    source = str(path)
    try:
        data = _read_regular(Path(path), source)
    except FileNotFoundError:
        raise SpecError([Problem(source, "", NO_VALUE, "file not found")]) from None
    except IsADirectoryError:
        raise SpecError([Problem(source, "", NO_VALUE,
                                 "is a directory, not a spec file")]) from None
    except OSError as exc:
        raise SpecError([Problem(source, "", NO_VALUE, f"cannot read: {exc.strerror}")]) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError([Problem(source, "", NO_VALUE,
                                 f"is not UTF-8 text (byte {exc.start})")]) from None
    if not text.strip():
        raise SpecError([Problem(source, "", NO_VALUE, "file is empty")])
    return text


def _read_regular(path: Path, source: str) -> bytes:
    """The bytes of a regular file (O_NONBLOCK so a FIFO cannot block the open; fstat on the
    opened descriptor, so the file checked is the file read)."""
    if stat.S_ISDIR(path.stat().st_mode):
        raise IsADirectoryError
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    with os.fdopen(fd, "rb", buffering=0) as handle:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise SpecError([Problem(source, "", NO_VALUE,
                                     f"is not a regular file (a {_file_kind(mode)}); give the "
                                     f"path of a spec file")])
        chunks, total = [], 0
        while total <= MAX_SPEC_BYTES:
            chunk = handle.read(min(1 << 20, MAX_SPEC_BYTES + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    if total > MAX_SPEC_BYTES:
        raise SpecError([Problem(source, "", NO_VALUE,
                                 f"file is larger than {MAX_SPEC_BYTES} bytes (the limit for a "
                                 f"spec)")])
    return b"".join(chunks)


def _file_kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "FIFO"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename,
    so a reader never sees a half-written file."""
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    folder = path.parent if str(path.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise BoomtoolError(f"{path}: cannot write: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise BoomtoolError(f"{path}: cannot write: {exc.strerror}") from None
