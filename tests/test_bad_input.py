"""The bad-input corpus (issue 17) against every command: each case ends with a clear error
(exit 1 for a bad spec, 2 for bad usage) naming the file and field or the option, with no
traceback, within bounded time and memory.

Fast lane: every command on every spec case in process (CliRunner), and the resource cases in a
subprocess under ``resource.setrlimit`` (2 GiB address space) and a 60 s timeout. Slow lane: the
whole corpus x commands in processes under the same limits (forks of a server that imported
boomtool once, so each case does not pay the imports), the kill test and the concurrent exports.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from boomtool.app.cli import cli

from .conftest import BOOMS, PAPER, ROOT, console_script

HARVESTER = BOOMS / "harvester-long-reach.yaml"
MEMORY_LIMIT = 2 * 1024**3  # bytes of address space
TIME_LIMIT = 60.0  # seconds
#: Subprocesses import boomtool from this checkout (not whatever is installed).
ENV = {**os.environ, "COLUMNS": "100",
       "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)}


@dataclass(frozen=True)
class Case:
    """One bad input: ``file`` is written by :func:`make_case` into the corpus folder; the
    error must name ``file`` (or ``names``) and contain every one of ``fields``."""

    id: str
    file: str
    fields: tuple[str, ...]
    names: str = ""


def _paper() -> dict:
    return yaml.safe_load(PAPER.read_text())


def _harvester() -> dict:
    return yaml.safe_load(HARVESTER.read_text())


def _dump(mapping: dict) -> str:
    return yaml.safe_dump(mapping, sort_keys=False, allow_unicode=False)


def _set(mapping: dict, path: tuple, value: object) -> dict:
    node = mapping
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return mapping


def _alias_bomb() -> str:
    text = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    prev = "a"
    for name in "bcdefghijkl":
        text += f"{name}: &{name} [{', '.join([f'*{prev}'] * 9)}]\n"
        prev = name
    return text


def _billion_laughs() -> str:
    entities = ['<!ENTITY lol "lol">'] + [
        f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">'
        for i in range(1, 10)]
    return ('<?xml version="1.0"?>\n<!DOCTYPE robot [\n' + "\n".join(entities)
            + '\n]>\n<robot name="&lol9;"/>\n')


def _with_urdf(ref: str) -> str:
    text = (BOOMS / "truck-loader.yaml").read_text()
    return text.replace("urdf: truck-loader.urdf", f"urdf: {ref}")


SPEC_CASES: list[Case] = [
    Case("alias-bomb", "bomb.yaml", ("aliases expand",)),
    Case("self-alias", "selfref.yaml", ("an alias refers to a value that contains it",)),
    Case("duplicate-key", "dup.yaml", ("duplicate key 'metadata'",)),
    Case("int-10^400", "bigint.yaml", ("geometry.boom_length_m", "out of range")),
    Case("int-5000-digits", "longint.yaml", ("integer of 5000 digits",)),
    Case("pressure-1.7e308", "pressure.yaml",
         ("lift.actuators.boom.cylinder.relief_pressure_bar", "plausible range")),
    Case("gain-1e300", "gain.yaml", ("control.tracking_gain_per_s", "plausible range")),
    Case("denormal-speed", "denormal.yaml",
         ("joints.extension.speed_pos_m_per_s", "plausible range")),
    # issue 31: 5e-324 deg/s² is 0 in rad/s² (it crashed simulate and export)
    Case("denormal-accel-deg", "denormal-accel.yaml",
         ("joints.slew.accel_deg_per_s2", "plausible range")),
    Case("cycle-speed-1e-300", "slowcycle.yaml", ("cycles[0].speed_m_per_s", "plausible")),
    Case("cycle-speed-1e300", "fastcycle.yaml", ("cycles[0].speed_m_per_s", "plausible")),
    Case("waypoints-2000", "waypoints.yaml", ("cycles[0].waypoints_m", "at most 1000")),
    Case("r-count-10^12", "rcount.yaml", ("schedule.r_count", "at most 1000")),
    Case("name-nul", "nul.yaml", ("metadata.name", "control character (U+0000")),
    Case("name-esc", "esc.yaml", ("metadata.name", "control character (U+001B")),
    Case("nan", "nan.yaml", ("joints.extension.upper_m", "finite")),
    Case("python-tag", "tag.yaml", ("could not determine a constructor",)),
    Case("not-utf8", "latin1.yaml", ("is not UTF-8",)),
    Case("empty", "empty.yaml", ("file is empty",)),
    Case("huge-file", "huge.yaml", ("larger than",)),
    Case("dev-zero", "zero.yaml", ("not a regular file (a character device)",)),
    Case("fifo", "fifo.yaml", ("not a regular file (a FIFO)",)),
    Case("directory", "folder.yaml", ("is a directory",)),
    Case("urdf-ref-dev-zero", "ref-zero.yaml", ("not a regular file",), names="zero.urdf"),
    Case("urdf-ref-fifo", "ref-fifo.yaml", ("not a regular file (a FIFO)",), names="fifo.urdf"),
    Case("billion-laughs-urdf", "laughs.urdf", ("must not contain a DOCTYPE",)),
    Case("misspelled-section", "typo.yaml", ("jonts", "did you mean joints?")),
    Case("lower-above-upper", "limits.yaml", ("joints.boom.lower_deg: 130", "less than upper")),
    Case("list-not-mapping", "list.yaml", ("a spec must be a mapping",)),
]


def make_corpus(folder: Path) -> None:
    """Write every case of SPEC_CASES (and the URDFs they refer to) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    texts = {
        "bomb.yaml": _alias_bomb(),
        "selfref.yaml": "metadata: &m {name: x, more: *m}\n",
        "dup.yaml": PAPER.read_text() + "metadata: {name: again}\n",
        "bigint.yaml": PAPER.read_text().replace("boom_length_m: 3.7",
                                                 "boom_length_m: 1" + "0" * 400),
        "longint.yaml": PAPER.read_text().replace("boom_length_m: 3.7",
                                                  "boom_length_m: " + "9" * 5000),
        "pressure.yaml": _dump(_set(_harvester(), ("lift", "actuators", "boom", "cylinder",
                                                   "relief_pressure_bar"), 1.7e308)),
        "gain.yaml": _dump(_set(_paper(), ("control", "tracking_gain_per_s"), 1e300)),
        "denormal.yaml": _dump(_set(_paper(), ("joints", "extension", "speed_pos_m_per_s"),
                                    5e-324)),
        "denormal-accel.yaml": _dump(_set(yaml.safe_load(
            (BOOMS / "paper-forwarder-accel.yaml").read_text()),
            ("joints", "slew", "accel_deg_per_s2"), 5e-324)),
        "slowcycle.yaml": _dump(_set(_paper(), ("cycles", 0, "speed_m_per_s"), 1e-300)),
        "fastcycle.yaml": _dump(_set(_paper(), ("cycles", 0, "speed_m_per_s"), 1e300)),
        "waypoints.yaml": _dump(_set(_paper(), ("cycles", 0, "waypoints_m"),
                                     [[1.5 + 0.01 * (i % 2), 1.0] for i in range(2000)])),
        "rcount.yaml": _dump(_set(_paper(), ("schedule",), {
            "type": "table", "r_start_m": 0.0, "r_stop_m": 8.0, "r_count": 10**12,
            "z_start_m": -4.0, "z_stop_m": 4.0, "z_count": 4, "d3_m": []})),
        "nul.yaml": _dump(_set(_paper(), ("metadata", "name"), "boom\x00")),
        "esc.yaml": _dump(_set(_paper(), ("metadata", "name"), "\x1b[2Jboom")),
        "nan.yaml": PAPER.read_text().replace("upper_m: 1.4", "upper_m: .nan"),
        "tag.yaml": "metadata: !!python/object/apply:os.system [echo pwned]\n",
        "empty.yaml": "",
        "huge.yaml": "#" * (5 * 1024 * 1024),
        "ref-zero.yaml": _with_urdf("zero.urdf"),
        "ref-fifo.yaml": _with_urdf("fifo.urdf"),
        "laughs.urdf": _billion_laughs(),
        "typo.yaml": PAPER.read_text().replace("joints:", "jonts:", 1),
        "limits.yaml": PAPER.read_text().replace("lower_deg: 8", "lower_deg: 130"),
        "list.yaml": "- 1\n- 2\n",
    }
    assert "upper_m: .nan" in texts["nan.yaml"] and "jonts:" in texts["typo.yaml"]
    for name, text in texts.items():
        (folder / name).write_text(text, encoding="utf-8")
    (folder / "latin1.yaml").write_bytes(PAPER.read_text().replace(
        "name: paper-forwarder", "name: Kran Größe").encode("latin-1", "replace"))
    for name in ("zero.yaml", "zero.urdf"):
        (folder / name).symlink_to("/dev/zero")
    for name in ("fifo.yaml", "fifo.urdf"):
        os.mkfifo(folder / name)
    (folder / "folder.yaml").mkdir()


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("corpus")
    make_corpus(folder)
    return folder


#: Every command that takes a spec, with the rest of its arguments ({out}: a fresh folder).
COMMANDS: dict[str, list[str]] = {
    "validate": ["validate", "{spec}"],
    "convert": ["convert", "{spec}", "-o", "{out}/converted.yaml"],
    "simulate": ["simulate", "{spec}", "-o", "{out}/series.csv"],
    "fit": ["fit", "{spec}", "-o", "{out}/fitted.yaml"],
    "export": ["export", "{spec}", "-o", "{out}/c"],
    "report": ["report", "{spec}", "-o", "{out}/report.html"],
    "tune": ["tune", "{spec}", "-o", "{out}/tuned"],
    "check": ["check", "{spec}", "--junit", "{out}/junit.xml"],
    "compare": ["compare", "{spec}"],
}


def _args(command: str, spec: Path, out: Path) -> list[str]:
    return [a.format(spec=spec, out=out) for a in COMMANDS[command]]


def _assert_clear_error(output: str, code: int, case: Case, spec: Path, command: str) -> None:
    assert code == 1, f"{command} {case.id}: exit {code}\n{output}"
    assert "Traceback" not in output, output
    assert (case.names or spec.name) in output, output
    for fragment in case.fields:
        assert fragment in output, f"{command} {case.id}: {fragment!r} missing in\n{output}"
    assert len(output) < 20_000, "the message must be bounded"


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("case", SPEC_CASES, ids=lambda c: c.id)
def test_every_command_refuses_every_bad_spec(corpus, tmp_path, command, case):
    spec = corpus / case.file
    result = CliRunner().invoke(cli, _args(command, spec, tmp_path))
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{command} {case.id}: {result.exception!r}")
    if command == "check" and case.id == "directory":  # check takes a folder: here an empty one
        assert result.exit_code == 2 and "no spec files found" in result.output
        return
    _assert_clear_error(result.output, result.exit_code, case, spec, command)
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == (["junit.xml"] if command == "check" else []), written


# ----------------------------------------------------------------------------- usage errors

USAGE_CASES: list[tuple[str, list[str], str]] = [
    ("simulate-dt-1e-6", ["simulate", "{paper}", "--dt", "1e-6"], "--dt"),
    ("simulate-speed-1e-6", ["simulate", "{paper}", "--speed", "1e-6"], "--speed"),
    ("simulate-speed-1e-300", ["simulate", "{paper}", "--speed", "1e-300"], "--speed"),
    ("simulate-speed-nan", ["simulate", "{paper}", "--speed", "nan"], "--speed"),
    ("simulate-dt-inf", ["simulate", "{paper}", "--dt", "inf"], "--dt"),
    ("compare-speed-1e-300", ["compare", "{paper}", "--speed", "1e-300"], "--speed"),
    ("fit-design-speed-inf", ["fit", "{paper}", "--design-speed", "inf"], "--design-speed"),
    ("tune-design-speed-nan", ["tune", "{paper}", "-o", "{out}/t", "--design-speed", "nan"],
     "--design-speed"),
    ("export-tolerance-nan", ["export", "{paper}", "-o", "{out}/c", "--tolerance-mm", "nan"],
     "--tolerance-mm"),
    ("export-huge-grid", ["export", "{paper}", "-o", "{out}/c", "--max-table-bytes",
                          "67108864", "--tolerance-mm", "0.01"], "--tolerance-mm"),
    ("export-o-empty", ["export", "{paper}", "-o", ""], "-o"),
    ("check-junit-folder", ["check", "{paper}", "--junit", "{out}"], "--junit"),
    ("simulate-o-folder", ["simulate", "{paper}", "-o", "{out}"], "--output"),
    ("report-o-folder", ["report", "{paper}", "-o", "{out}"], "--output"),
    ("tune-o-file", ["tune", "{paper}", "-o", "{paper}"], "--output"),
    ("convert-onto-itself", ["convert", "{copy}", "-o", "{copy}"], "--force"),
    ("fit-tradeoff-nan", ["fit", "{paper}", "--tradeoff", "nan"], "--tradeoff"),
    ("fit-grid-1000", ["fit", "{paper}", "--grid", "1000"], "--grid"),
    ("fit-many-tradeoffs", ["fit", "{paper}", "--tradeoff", ",".join(["1"] * 10)],
     "--tradeoff"),
    ("tune-grid-1000", ["tune", "{paper}", "-o", "{out}/t", "--grid", "1000"], "--grid"),
]


def _usage_args(args: list[str], out: Path) -> list[str]:
    copy = out / "copy.yaml"
    if not copy.exists():
        copy.write_text(PAPER.read_text())
    return [a.format(paper=PAPER, out=out, copy=copy) for a in args]


@pytest.mark.parametrize("case_id,args,option", USAGE_CASES, ids=[c[0] for c in USAGE_CASES])
def test_bad_options_are_usage_errors(tmp_path, case_id, args, option):
    before = PAPER.read_bytes()
    result = CliRunner().invoke(cli, _usage_args(args, tmp_path))
    assert result.exit_code == 2, f"{case_id}: exit {result.exit_code}\n{result.output}"
    assert "Traceback" not in result.output
    assert option in result.output, result.output
    assert PAPER.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["copy.yaml"])
    if case_id == "convert-onto-itself":
        assert (tmp_path / "copy.yaml").read_text() == PAPER.read_text()


def test_bad_criteria_structure(tmp_path):
    for text, words in (("- 1\n", "must be a mapping"), ("defaults: [1]\n", "defaults"),
                        ("variants: x\n", "variants"), ("variants: {a: [1]}\n", "variants.a")):
        path = tmp_path / "criteria.yaml"
        path.write_text(text)
        result = CliRunner().invoke(cli, ["check", str(PAPER), "--criteria", str(path)])
        assert (result.exit_code == 1 and result.exception is None) or isinstance(
            result.exception, SystemExit), result.output
        assert str(path) in result.output and words in result.output, result.output


# ----------------------------------------------------------------------------- bounded runs

def run_bounded(args: list[str], cwd: Path, timeout: float = TIME_LIMIT,
                memory: int = MEMORY_LIMIT) -> tuple[int, str, float]:
    """``boomtool args`` in a subprocess limited to ``memory`` bytes of address space and
    ``timeout`` seconds; (exit code, stdout + stderr, seconds)."""
    limit = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({memory}, {memory}))
        sys.argv = ["boomtool"] + {args!r}
        from boomtool.app.cli import main
        main()
    """)
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-c", limit], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env=ENV)
    return done.returncode, done.stdout + done.stderr, time.monotonic() - start


RESOURCE_SPEC_CASES = ("alias-bomb", "int-5000-digits", "huge-file", "dev-zero", "fifo",
                       "billion-laughs-urdf", "urdf-ref-fifo", "waypoints-2000",
                       "r-count-10^12", "cycle-speed-1e-300")


@pytest.mark.parametrize("case", [c for c in SPEC_CASES if c.id in RESOURCE_SPEC_CASES],
                         ids=lambda c: c.id)
def test_resource_cases_are_bounded(corpus, tmp_path, case):
    spec = corpus / case.file
    code, output, _ = run_bounded(_args("validate", spec, tmp_path), tmp_path)
    _assert_clear_error(output, code, case, spec, "validate")


@pytest.mark.parametrize("case_id", ["simulate-dt-1e-6", "simulate-speed-1e-300",
                                     "export-huge-grid", "compare-speed-1e-300"])
def test_resource_options_are_bounded(tmp_path, case_id):
    (args, option), = [(a, o) for i, a, o in USAGE_CASES if i == case_id]
    code, output, _ = run_bounded(_usage_args(args, tmp_path), tmp_path)
    assert code == 2, output
    assert option in output and "the limit is" in output and "Traceback" not in output


#: A server that imports boomtool once and forks one child per request: the child sets the
#: memory limit and an alarm (SIGALRM ends it at the time limit), runs ``boomtool args`` with
#: stdout and stderr in files, and exits with the command's code; the server answers
#: {"code", "output"} (code -14: the alarm). Run once per command on a missing file first, so
#: the modules a command imports on bad input are loaded before the forks.
FORK_SERVER = textwrap.dedent("""
    import json, os, resource, signal, sys, tempfile, traceback
    from boomtool.app.cli import main

    def run(args):
        # main() points the temp folder at its own run folder and removes that at the end
        saved = os.environ.get("TMPDIR"), tempfile.tempdir
        sys.argv = ["boomtool"] + args
        try:
            main()
        except SystemExit as exc:
            if exc.code is None or isinstance(exc.code, int):
                return exc.code or 0
            print(exc.code, file=sys.stderr)
            return 1
        finally:
            tempfile.tempdir = saved[1]
            if saved[0] is None:
                os.environ.pop("TMPDIR", None)
            else:
                os.environ["TMPDIR"] = saved[0]
        return 0

    def serve(req, out_path, err_path):
        pid = os.fork()
        if pid == 0:
            os.chdir(req["cwd"])
            resource.setrlimit(resource.RLIMIT_AS, (req["memory"], req["memory"]))
            signal.alarm(max(1, int(req["timeout"])))
            for fd, path in ((1, out_path), (2, err_path)):
                os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
            code = 1
            try:
                code = run(req["args"])
            except BaseException:  # as an uncaught exception ends a process: traceback, 1
                traceback.print_exc()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        with open(out_path, errors="replace") as o, open(err_path, errors="replace") as e:
            return code, o.read() + e.read()

    with tempfile.TemporaryDirectory() as tmp:
        warm, out_path, err_path = (os.path.join(tmp, n) for n in ("missing.yaml", "o", "e"))
        real_out = os.dup(1)
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
        for args in json.loads(sys.argv[1]):
            run([a.format(spec=warm, out=tmp) for a in args])
        sys.stdout.flush()
        os.dup2(real_out, 1)
        for line in sys.stdin:
            code, output = serve(json.loads(line), out_path, err_path)
            sys.stdout.write(json.dumps({"code": code, "output": output}) + "\\n")
            sys.stdout.flush()
""")


@pytest.fixture(scope="module")
def forked_boomtool():
    """``run(args, cwd)`` -> (exit code, stdout + stderr) of ``boomtool args`` in a fresh
    process (a fork of :data:`FORK_SERVER`) under the corpus's memory and time limits."""
    server = subprocess.Popen([sys.executable, "-c", FORK_SERVER,
                               json.dumps(list(COMMANDS.values()))], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              env=ENV)
    assert server.stdin is not None and server.stdout is not None

    def run(args: list[str], cwd: Path) -> tuple[int, str]:
        request = {"args": args, "cwd": str(cwd), "memory": MEMORY_LIMIT,
                   "timeout": TIME_LIMIT}
        server.stdin.write(json.dumps(request) + "\n")
        server.stdin.flush()
        answer = json.loads(server.stdout.readline())
        return answer["code"], answer["output"]

    yield run
    server.stdin.close()
    server.wait(timeout=30)


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("case", SPEC_CASES, ids=lambda c: c.id)
def test_corpus_bounded_in_subprocess(corpus, tmp_path, forked_boomtool, command, case):
    spec = corpus / case.file
    code, output = forked_boomtool(_args(command, spec, tmp_path), tmp_path)
    if command == "check" and case.id == "directory":
        assert code == 2 and "no spec files found" in output
        return
    _assert_clear_error(output, code, case, spec, command)


# ----------------------------------------------------------------------------- check goes on

def test_check_reports_each_bad_variant_and_writes_junit(corpus, tmp_path):
    """A folder of bad variants (non-UTF-8, FIFO, /dev/zero, alias bomb, ...) under --jobs 2:
    one failing row each, the table and the JUnit still written, no hang."""
    folder = tmp_path / "variants"
    folder.mkdir()
    for case in SPEC_CASES:
        if case.id in ("not-utf8", "fifo", "dev-zero", "alias-bomb", "nan", "empty",
                       "name-esc", "duplicate-key"):
            source = corpus / case.file
            target = folder / case.file
            if source.is_fifo():
                os.mkfifo(target)
            elif source.is_symlink():
                target.symlink_to(os.readlink(source))
            else:
                target.write_bytes(source.read_bytes())
    (folder / "nan.yml").write_bytes((folder / "nan.yaml").read_bytes())  # same stem: "nan"
    junit = tmp_path / "junit.xml"
    code, output, _ = run_bounded(["check", str(folder), "--jobs", "2", "--junit", str(junit)],
                                  tmp_path)
    assert code == 1, output
    assert "Traceback" not in output
    rows = [line for line in output.splitlines() if line.rstrip().endswith(("PASS", "FAIL"))]
    assert len(rows) == 9, output
    assert "is not UTF-8" in output and "not a regular file (a FIFO)" in output
    assert "the variant name 'nan' is also used by" in output
    assert "\x1b" not in output
    xml = junit.read_text()
    assert xml.count("<testsuite ") == 9
    assert "measured None" not in xml and "threshold None" not in xml


def test_check_crash_in_a_worker_is_one_row(tmp_path):
    from boomtool.app import check as gating

    def explode(path: str, criteria: gating.Criteria) -> gating.VariantResult:
        raise ZeroDivisionError("float division by zero")

    row = gating._guarded(explode, "a/b.yaml", gating.Criteria())
    assert not row.passed and row.variant == "b"
    assert "internal error while checking: ZeroDivisionError" in row.gates[0].message
    assert all(g.passed is False for g in row.gates)


def test_junit_failure_text_has_no_none():
    from boomtool.adapters.io.check_results import junit_failure_text
    from boomtool.core.gates import GateResult

    assert junit_failure_text(GateResult("cycles", False, None, None, "x")) == "x"
    assert junit_failure_text(GateResult("slowdown", False, 0.5, 0.25, "slow")) == (
        "measured 0.5, threshold 0.25: slow")


# ----------------------------------------------------------------------------- outputs

def test_stale_files_are_replaced_and_foreign_files_kept(tmp_path):
    from boomtool.adapters.io.files import MANIFEST_NAME, StagedFolder

    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with StagedFolder(out) as stage:
        (stage.path / "a.a2l").write_text("float32")
        (stage.path / "t.c").write_text("float")
        assert stage.commit() == ["a.a2l", "t.c"]
    with StagedFolder(out) as stage:
        (stage.path / "t.c").write_text("int16")
        stage.commit()
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST_NAME, "notes.txt", "t.c"]
    assert (out / "t.c").read_text() == "int16" and (out / "notes.txt").read_text() == "mine"
    (out / "user.c").write_text("user code")
    with StagedFolder(out) as stage, pytest.raises(Exception, match="did not write"):
        (stage.path / "user.c").write_text("generated")
        stage.commit()
    assert (out / "user.c").read_text() == "user code"
    assert not [p for p in tmp_path.iterdir() if ".stage-" in p.name]


def test_export_a2l_then_int16_leaves_no_stale_a2l(tmp_path):
    out = tmp_path / "c"
    small = ["--max-table-bytes", "2000", "--node-values", "sampled"]
    runner = CliRunner()
    assert runner.invoke(cli, ["export", str(PAPER), "-o", str(out), "--a2l", *small]
                         ).exit_code == 0
    assert (out / "paper_forwarder.a2l").exists()
    done = runner.invoke(cli, ["export", str(PAPER), "-o", str(out), "--fixed", "int16", *small])
    assert done.exit_code == 0, done.output
    assert not (out / "paper_forwarder.a2l").exists()
    manifest = json.loads((out / ".boomtool-manifest.json").read_text())
    assert sorted(manifest["files"]) == sorted(
        str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()
        and p.name != ".boomtool-manifest.json")


def _no_stage_left(parent: Path) -> bool:
    return not [p for p in parent.iterdir() if ".stage-" in p.name]


def _ctrl_c_as_at_a_terminal() -> None:
    """In the child before it starts: SIGINT's default action, as in a terminal's foreground
    job. A parent started in the background of a script (``pytest ... &``) passes SIGINT on
    ignored, and Python then never turns it into KeyboardInterrupt: the export would go on."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_killed_export_leaves_nothing(tmp_path, sig):
    """Kill ``export --verify`` while it compiles: no output folder, no staging folder, no
    harness binaries in the temp folder. The compiler found first on PATH is a stand-in that
    says it started and then waits, so the signal always arrives during the compile (with the
    real compiler, a fast machine could finish the export before the signal)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "c"
    started = tmp_path / "compiler-started"
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    stand_in = bin_dir / "cc"
    stand_in.write_text(f"#!/bin/sh\ntouch '{started}'\nexec sleep 120\n")
    stand_in.chmod(0o755)
    env = {**ENV, "TMPDIR": str(tmp), "PATH": f"{bin_dir}{os.pathsep}{ENV.get('PATH', '')}"}
    proc = subprocess.Popen([console_script("boomtool"), "export", str(PAPER), "-o", str(out),
                             "--verify", "--node-values", "sampled"], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_ctrl_c_as_at_a_terminal)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not started.exists() and proc.poll() is None:
        time.sleep(0.05)
    assert started.exists(), "the verification never started its compiler"
    assert list(tmp.glob("boomtool-run-*/boomtool-verify-*")), "no verification folder"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert b"Traceback" not in err, err
    assert not out.exists()
    assert _no_stage_left(tmp_path)
    assert list(tmp.iterdir()) == []


@pytest.mark.slow
def test_concurrent_exports_into_one_folder(tmp_path):
    """Two ``export --verify`` runs into one folder at once (two, as many as the cores CI has:
    more would only take turns): every verification passes and the folder holds one complete
    package, byte-identical to a run of its own without ``--verify`` (so verification writes
    no file and changes no byte either)."""
    out = tmp_path / "c"
    args = [console_script("boomtool"), "export", str(PAPER), "-o", str(out), "--verify",
            "--node-values", "sampled", "--max-table-bytes", "4000", "--json"]
    procs = [subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, env=ENV,
                              stderr=subprocess.PIPE) for _ in range(2)]
    results = [p.communicate(timeout=600) for p in procs]
    for proc, (stdout, stderr) in zip(procs, results, strict=True):
        assert proc.returncode == 0, stderr
        assert json.loads(stdout)["verification"]["passed"] is True
    alone = tmp_path / "alone"
    subprocess.run([*args[:4], str(alone), *args[6:]], check=True, capture_output=True, env=ENV)
    files = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(alone) for p in alone.rglob("*") if p.is_file())
    for name in files:
        assert (out / name).read_bytes() == (alone / name).read_bytes(), name
    assert _no_stage_left(tmp_path)


# ----------------------------------------------------------------------------- messages

def test_validate_fail_and_reasons_on_one_stream(corpus):
    result = CliRunner().invoke(cli, ["validate", str(corpus / "limits.yaml")])
    assert result.exit_code == 1
    assert "FAIL" in result.stdout and "must be less than upper" in result.stdout
    assert result.stderr == ""


def test_top_level_help_keeps_whole_sentences():
    result = CliRunner().invoke(cli, ["--help"], terminal_width=80)
    assert result.exit_code == 0
    commands = result.output.split("Commands:")[1]
    assert "..." not in commands
    text = "".join(commands.split())  # wrapping may break lines anywhere, even after a hyphen
    for name, command in cli.commands.items():
        first = command.get_short_help_str(limit=10_000)
        assert first.endswith(".") and "".join(first.split()) in text, name


def test_escapes_are_not_echoed_raw(corpus):
    result = CliRunner().invoke(cli, ["validate", str(corpus / "esc.yaml")])
    assert result.exit_code == 1
    assert "\x1b" not in result.output and "\\x1b" in result.output


# tune lists and replaces only its own files: tests/test_check_tune.py's whole tune run


@pytest.mark.parametrize("case_id", [
    "joystick-t-1e5", "joystick-t-1e308", "sweep-grid-20000", "sweep-count-1e9",
    pytest.param("export-verify", marks=pytest.mark.slow)])  # slow: compiles and runs (~6 s)
def test_budgets_and_verify_hold_under_the_corpus_limits(tmp_path, case_id):
    """Issue 31 under the corpus's 2 GiB / 60 s: a joystick trace beyond the step budget and a
    sweep beyond its variant budget are refused before any work; `export --verify` runs, the
    sanitizer build reported as not run (ASan cannot reserve its shadow memory there)."""
    if case_id.startswith("joystick"):
        trace = tmp_path / "long.csv"
        end = "100000" if case_id.endswith("1e5") else "1e308"
        trace.write_text(f"t_s,radial,vertical,slew\n0,0,0,0\n{end},0.5,0,0\n")
        code, output, _ = run_bounded(["simulate", str(PAPER), "--joystick", str(trace)],
                                      tmp_path)
        assert code == 1 and str(trace) in output and "500,000 steps" in output
    elif case_id.startswith("sweep"):
        vary = (["--vary", "geometry.boom_length_m=3:4:200", "--vary",
                 "geometry.jib_length_m=2:3:100"] if case_id.endswith("20000")
                else ["--vary", "geometry.boom_length_m=3:4:1000000000"])
        code, output, _ = run_bounded(["sweep", str(PAPER), "-o", str(tmp_path / "s"), *vary],
                                      tmp_path)
        assert code == 2 and ("the budget is 10,000" in output or "at most 10,000" in output)
        assert not (tmp_path / "s").exists()
    else:
        code, output, _ = run_bounded(["export", str(PAPER), "-o", str(tmp_path / "c"),
                                       "--verify", "--max-table-bytes", "3000"], tmp_path)
        assert code == 0, output
        assert "sanitizer build (ASan+UBSan): not run" in output
    assert "Traceback" not in output
