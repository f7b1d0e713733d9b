"""Reading and atomically writing files, with errors that name the file."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from boomtool.core.errors import NO_VALUE, BoomtoolError, Problem, SpecError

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


#: The list of files boomtool wrote into an output folder (relative path: SHA-256).
MANIFEST_NAME = ".boomtool-manifest.json"


class StagedFolder:
    """An output folder built in a staging folder beside it and moved into place only when
    complete (and, if the caller checks it, verified)::

        with StagedFolder(out_dir) as stage:
            write_atomic(stage.path / "a.c", text)   # ... then verify stage.path
            names = stage.commit()                   # or leave without commit: nothing moved

    The staging folder is removed on leaving the ``with`` in every case (errors, Ctrl-C, and
    SIGTERM once :func:`boomtool.app.cli.main` turns it into an exception), so a killed run leaves
    nothing behind. :meth:`commit`, under an exclusive lock on the output folder (concurrent
    runs into one folder take turns; each one built and verified its own stage), replaces the
    files boomtool wrote there before (listed in ``.boomtool-manifest.json``), removes those the
    new output no longer has (unless changed since), and never touches any other file: a file
    of the same name that boomtool did not write is an error, unless it is byte-identical.
    It never writes or deletes through a symbolic link inside the output folder (a link there,
    to a sub-folder or a file, is an error naming it). A stage whose run was killed (SIGKILL,
    power) is removed by the next run into the same folder: each stage holds a lock on its
    ``.owner`` file (with the owner's pid) while its run lives.
    """

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self.path = Path()

    def __enter__(self) -> StagedFolder:
        import fcntl

        parent = self.out_dir.resolve().parent
        prefix = f".{self.out_dir.name}.stage-"
        try:
            parent.mkdir(parents=True, exist_ok=True)
            _remove_dead_stages(parent, prefix)
            self.path = Path(tempfile.mkdtemp(prefix=f"{prefix}{os.getpid()}-", dir=parent))
            self._owner: int | None = os.open(self.path / OWNER_NAME,
                                              os.O_WRONLY | os.O_CREAT, 0o600)
            fcntl.flock(self._owner, fcntl.LOCK_EX | fcntl.LOCK_NB)
            os.write(self._owner, f"{os.getpid()}\n".encode())
        except OSError as exc:
            raise BoomtoolError(f"{self.out_dir}: cannot create a staging folder next to it: "
                                f"{exc.strerror}") from None
        return self

    def __exit__(self, *exc: object) -> None:
        import shutil

        owner = getattr(self, "_owner", None)
        if owner is not None:
            os.close(owner)
            self._owner = None
        shutil.rmtree(self.path, ignore_errors=True)

    def staged_files(self) -> dict[str, bytes]:
        """Every file in the staging folder: {relative path: bytes} (its lock file aside)."""
        return {p.relative_to(self.path).as_posix(): p.read_bytes()
                for p in sorted(self.path.rglob("*")) if p.is_file()
                and p.relative_to(self.path).as_posix() != OWNER_NAME}

    def commit(self) -> list[str]:
        """Move the staged files into the output folder (see the class); their names."""
        import fcntl
        import hashlib
        import json

        files = self.staged_files()
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            lock = os.open(self.out_dir, os.O_RDONLY)
        except OSError as exc:
            raise BoomtoolError(f"{self.out_dir}: cannot write: {exc.strerror}") from None
        try:
            fcntl.flock(lock, fcntl.LOCK_EX)
            old = read_manifest(self.out_dir)
            links = sorted({link for name in (*files, *old)
                            if (link := _symlink_on_the_way(self.out_dir, name)) is not None})
            if links:
                raise BoomtoolError(
                    f"{self.out_dir}: {', '.join(links[:5])} is a symbolic link inside the "
                    f"output folder; boomtool never writes or deletes through one, and nothing "
                    f"was written: remove the link or choose another folder")
            digests = {name: hashlib.sha256(data).hexdigest() for name, data in files.items()}
            clashes = [name for name, data in files.items()
                       if name not in old and _differs(self.out_dir / name, data)]
            if clashes:
                raise BoomtoolError(
                    f"{self.out_dir}: {', '.join(clashes[:5])} exist(s) and boomtool did not "
                    f"write them (not in {MANIFEST_NAME}); nothing was written: move them away "
                    f"or choose another folder")
            for name in files:
                target = self.out_dir / name
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(self.path / name, target)
            for name, digest in old.items():
                stale = self.out_dir / name
                if name not in files and stale.is_file() and _sha256(stale) == digest:
                    stale.unlink()
            manifest = {"written_by": "boomtool", "files": digests}
            write_atomic(self.out_dir / MANIFEST_NAME,
                         json.dumps(manifest, indent=1, sort_keys=True) + "\n")
        except OSError as exc:
            raise BoomtoolError(f"{self.out_dir}: cannot write: {exc.strerror}") from None
        finally:
            os.close(lock)
        return sorted(files)


#: The lock file in a staging folder: held (flock) by the run that owns it, with its pid.
OWNER_NAME = ".owner"


def _remove_dead_stages(parent: Path, prefix: str) -> None:
    """Remove the staging folders ``prefix*`` in ``parent`` whose run is gone: their
    ``.owner`` lock can be taken (a stage without one is left alone: not ours)."""
    import fcntl
    import shutil

    for stage in parent.glob(f"{prefix}*"):
        owner = stage / OWNER_NAME
        if stage.is_symlink() or not stage.is_dir() or not owner.is_file():
            continue
        try:
            fd = os.open(owner, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # its run is alive
            os.close(fd)
            continue
        shutil.rmtree(stage, ignore_errors=True)
        os.close(fd)


def _symlink_on_the_way(out_dir: Path, name: str) -> str | None:
    """The first part of ``name`` (relative to ``out_dir``; the file itself included) that is a
    symbolic link, as a path relative to ``out_dir``; None if there is none."""
    path = Path(out_dir)
    for part in Path(name).parts:
        path = path / part
        if path.is_symlink():
            return path.relative_to(out_dir).as_posix()
    return None


def read_manifest(out_dir: Path) -> dict[str, str]:
    """{relative path: sha256} of what boomtool wrote into ``out_dir`` ({} if none)."""
    import json

    try:
        data = json.loads((Path(out_dir) / MANIFEST_NAME).read_text(encoding="utf-8"))
        files = data["files"]
        return {str(k): str(v) for k, v in files.items() if ".." not in Path(str(k)).parts
                and not Path(str(k)).is_absolute()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _differs(path: Path, data: bytes) -> bool:
    """Whether an existing ``path`` holds something other than ``data`` (absent: False)."""
    if not path.exists() and not path.is_symlink():
        return False
    try:
        return not path.is_file() or path.read_bytes() != data
    except OSError:
        return True
