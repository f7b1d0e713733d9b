"""Output folders that cannot be turned against the user (issue 31): no write or delete through
a symbolic link inside the output folder, stale stages of killed runs removed by the next run,
outputs that cannot be written refused up front (/proc, a dangling link)."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import subprocess
import sys
import textwrap

import pytest
from click.testing import CliRunner

from boomtool.adapters.io.files import OWNER_NAME, StagedFolder, write_atomic
from boomtool.app.cli import cli
from boomtool.core.errors import BoomtoolError

from .conftest import PAPER

SMALL = ["--max-table-bytes", "3000", "--node-values", "sampled"]


def _export(out) -> object:
    return CliRunner().invoke(cli, ["export", str(PAPER), "-o", str(out), *SMALL])


def test_a_manifest_entry_through_a_linked_folder_deletes_nothing_outside(tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    assert _export(out).exit_code == 0
    elsewhere.mkdir()
    victim = elsewhere / "victim.txt"
    victim.write_text("victim\n")
    (out / "link").symlink_to(elsewhere)
    manifest = json.loads((out / ".boomtool-manifest.json").read_text())
    manifest["files"]["link/victim.txt"] = hashlib.sha256(b"victim\n").hexdigest()
    (out / ".boomtool-manifest.json").write_text(json.dumps(manifest))
    done = _export(out)
    assert done.exit_code == 1 and "link is a symbolic link inside the output folder" in \
        done.output and "Traceback" not in done.output
    assert victim.read_text() == "victim\n"


def test_a_linked_sub_folder_is_not_written_through(tmp_path):
    out, outside = tmp_path / "out", tmp_path / "outside"
    assert _export(out).exit_code == 0
    outside.mkdir()
    for p in (out / "verify").iterdir():
        p.unlink()
    (out / "verify").rmdir()
    (out / "verify").symlink_to(outside)
    done = _export(out)
    assert done.exit_code == 1 and "verify is a symbolic link" in done.output
    assert list(outside.iterdir()) == []


def test_a_linked_file_is_not_replaced(tmp_path):
    out, target = tmp_path / "out", tmp_path / "target.c"
    assert _export(out).exit_code == 0
    target.write_text("mine\n")
    (out / "paper_forwarder.c").unlink()
    (out / "paper_forwarder.c").symlink_to(target)
    done = _export(out)
    assert done.exit_code == 1 and "paper_forwarder.c is a symbolic link" in done.output
    assert target.read_text() == "mine\n"


def test_a_killed_runs_stage_is_removed_by_the_next_run_and_a_live_one_kept(tmp_path):
    out = tmp_path / "out"
    # a run killed with SIGKILL: its stage stays, nobody holds its .owner lock
    script = textwrap.dedent(f"""
        import os, signal
        from pathlib import Path
        from boomtool.adapters.io.files import StagedFolder
        stage = StagedFolder(Path({str(out)!r})).__enter__()
        (stage.path / "half.c").write_text("half")
        print(stage.path, flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == -9
    dead = tmp_path / done.stdout.strip().rsplit("/", 1)[1]
    assert dead.is_dir() and (dead / OWNER_NAME).is_file()
    # a live run's stage: its lock is held
    live = tmp_path / f".{out.name}.stage-live"
    live.mkdir()
    fd = os.open(live / OWNER_NAME, os.O_WRONLY | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    # a folder that only looks like a stage (no .owner): not ours, left alone
    other = tmp_path / f".{out.name}.stage-other"
    other.mkdir()
    try:
        with StagedFolder(out) as stage:
            write_atomic(stage.path / "a.txt", "a")
            assert stage.commit() == ["a.txt"]
        assert not dead.exists() and live.is_dir() and other.is_dir()
        assert not list(tmp_path.glob(f".{out.name}.stage-[0-9]*"))
    finally:
        os.close(fd)


@pytest.mark.parametrize("make, words", [
    (lambda tmp: "/proc/boomtool-out", "cannot write into /proc"),
    (lambda tmp: _dangling(tmp), "is a dangling symbolic link"),
])
def test_outputs_that_cannot_be_written_are_refused_up_front(tmp_path, make, words):
    out = make(tmp_path)
    done = _export(out)
    assert done.exit_code == 2 and words in done.output
    assert not (tmp_path / "nowhere").exists()  # the link's target folder was not made


def _dangling(tmp):
    link = tmp / "out"
    link.symlink_to(tmp / "nowhere" / "deep" / "x")
    return link


def test_staged_folder_refuses_to_start_where_it_cannot(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(BoomtoolError, match="cannot create a staging folder"):
        StagedFolder(blocker / "out").__enter__()
