"""``boomtool check``'s outputs: the text table, the JSON and JUnit XML of the variants' gates."""

from __future__ import annotations

import math
from dataclasses import asdict
from xml.etree import ElementTree as ET

from boomtool.adapters.io.gate_text import gate_value_text
from boomtool.core.errors import printable
from boomtool.core.gates import GATES, GateResult, VariantResult

#: How the table names the controller a variant's gates judged (VariantResult.controller).
CONTROLLER_TEXT = {"c": "c (the generated C step, compiled into the loop)",
                   "python": "python (the Python model of the controller)",
                   "c+python": "c+python (the C step where it built, else the Python model)"}


def format_table(results: list[VariantResult]) -> str:
    width = max([len(r.variant) for r in results] + [7])
    lines = [f"{'variant':<{width}}  " + "  ".join(f"{g:<20}" for g in GATES) + "  result"]
    for r in results:
        cells = []
        for g in r.gates:
            mark = {True: "ok", False: "FAIL", None: "off"}[g.passed]
            # in the gate's unit, as the report prints it (not 1.38e+05/1)
            text = mark if g.value is None else f"{mark} {gate_value_text(g.gate, g.value)}"
            if g.value is not None and g.threshold is not None:
                text += f"/{gate_value_text(g.gate, g.threshold)}"
            cells.append(f"{text:<20}")
        lines.append(f"{r.variant:<{width}}  " + "  ".join(cells) + "  "
                     + ("PASS" if r.passed else "FAIL"))
    lines += [f"  {r.variant}: controller judged: {CONTROLLER_TEXT.get(r.controller, r.controller)}"
              for r in results if r.controller != "-"]
    failures = [(r.variant, g) for r in results for g in r.gates if g.passed is False]
    for variant, g in failures:
        lines.append(f"  {variant}: {g.gate}: {g.message}")
    lines += [f"  {r.variant}: warning: {w}" for r in results for w in r.warnings]
    lines += [line for r in results for line in scenario_summary(r)]
    return "\n".join(lines)


def scenario_summary(r: VariantResult, shown: int = 6) -> list[str]:
    """The scenario battery's result of a variant in a few lines: runs, plants, and the
    scenarios that fail on each plant with the gates they fail."""
    if not r.scenarios:
        return []
    plants = list(dict.fromkeys(row["plant"] for row in r.scenarios))
    names = dict.fromkeys(row["scenario"] for row in r.scenarios)
    bad = [row for row in r.scenarios if not row["passed"]]
    lines = [f"  {r.variant}: scenarios: {len(names)} on {len(plants)} plant(s) "
             f"({', '.join(plants)}): {len(r.scenarios) - len(bad)} of {len(r.scenarios)} "
             f"runs pass"]
    for plant in plants:
        rows = [row for row in bad if row["plant"] == plant]
        if not rows:
            continue
        text = "; ".join(f"{row['scenario']} ({', '.join(row['failed']) or 'error'})"
                         for row in rows[:shown])
        more = f"; and {len(rows) - shown} more" if len(rows) > shown else ""
        lines.append(f"    {plant} plant fails: {text}{more}")
    return lines


def to_json(results: list[VariantResult]) -> dict:
    def clean(value: object) -> object:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    return {"passed": all(r.passed for r in results), "variants": [
        {"variant": r.variant, "path": r.path, "passed": r.passed, "controller": r.controller,
         "gates": [{k: clean(v) for k, v in asdict(g).items()} for g in r.gates],
         "warnings": list(r.warnings),
         "scenarios": [{k: clean(v) for k, v in row.items()} for row in r.scenarios]}
        for r in results]}


def junit_failure_text(g: GateResult) -> str:
    """A failed gate's JUnit text: the measured value and threshold where the gate has them
    (never ``None``), then the message."""
    figures = []
    if g.value is not None:
        figures.append(f"measured {g.value:.6g}")
    if g.threshold is not None:
        figures.append(f"threshold {g.threshold:.6g}")
    return ", ".join(figures) + (": " if figures else "") + printable(g.message, limit=4000)


def to_junit(results: list[VariantResult]) -> str:
    """JUnit XML: a testsuite per variant, a testcase per gate (turned-off gates skipped), and
    per variant with a scenario battery a testsuite of its runs (a testcase per scenario and
    plant); the root counts them all."""
    root = ET.Element("testsuites", name="boomtool check",
                      tests=str(sum(len(r.gates) + len(r.scenarios) for r in results)),
                      failures=str(sum(g.passed is False for r in results for g in r.gates)
                                   + sum(not x["passed"] for r in results for x in r.scenarios)))
    for r in results:
        suite = ET.SubElement(root, "testsuite", name=printable(r.variant),
                              tests=str(len(r.gates)),
                              failures=str(sum(g.passed is False for g in r.gates)),
                              skipped=str(sum(g.passed is None for g in r.gates)))
        properties = ET.SubElement(suite, "properties")
        ET.SubElement(properties, "property", name="controller", value=r.controller)
        for g in r.gates:
            case = ET.SubElement(suite, "testcase", name=g.gate, classname=printable(r.variant))
            if g.passed is False:
                failure = ET.SubElement(case, "failure", message=printable(g.message, 4000),
                                        type="gate")
                failure.text = junit_failure_text(g)
            elif g.passed is None:
                ET.SubElement(case, "skipped", message="gate turned off by the criteria file")
        if r.scenarios:
            _scenario_suite(root, r)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _scenario_suite(root: ET.Element, r: VariantResult) -> None:
    """A variant's scenario runs as one testsuite, a testcase per scenario and plant."""
    rows = r.scenarios
    suite = ET.SubElement(root, "testsuite", name=printable(f"{r.variant} scenarios"),
                          tests=str(len(rows)), failures=str(sum(not x["passed"] for x in rows)),
                          skipped="0")
    ET.SubElement(suite, "properties")
    for row in rows:
        case = ET.SubElement(suite, "testcase", name=f"{row['scenario']} [{row['plant']}]",
                             classname=printable(f"{r.variant}.scenarios"))
        if not row["passed"]:
            text = row["error"] or ("fails " + ", ".join(row["failed"]))
            failure = ET.SubElement(case, "failure", message=printable(text, 4000),
                                    type="scenario")
            failure.text = printable(f"{text}: end stop {row['end_stop_share']:.3f}, off line "
                                     f"{row['off_line_m'] * 1e3:.1f} mm, accel "
                                     f"{row['accel_ratio']:.3f} x limit, chatter "
                                     f"{row['chatter_per_s']:.2f} /s", 4000)
