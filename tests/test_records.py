"""What users keep: the records of 0.3.0 are made again, field for field (fields may be added).

``tests/data/records-0.3.0`` holds files made before issue 29 moved the task settings, the
design parameters and the modules (its README says how). Each is made again here with the
same settings, and every field of the old file must be in the new one with the same value;
numbers to 1e-12 relative (an order of additions may change in a move, nothing more).
"""

import json
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

from pmwm_pin.cli import main
from pmwm_pin.design.description import rooted_at_base
from pmwm_pin.outputs.bundle import WHOLE_GROUP
from pmwm_pin.task import Task
from pmwm_pin.tasks import optimize as opt
from pmwm_pin.tasks.study import StudyConfig, run_study

BEFORE = Path(__file__).parent / "data" / "records-0.3.0"
QUICK = {"samples": 61, "resolution": 0.004, "sweep_spacing": 0.06, "figure_spacing": 0.03}
UNTIMED = {"seconds"}  # the time an evaluation took is no record of what it found


def kept(old, new, where="") -> list[str]:
    """Where ``new`` differs from ``old``: a field of old missing or changed in new."""
    if isinstance(old, dict):
        if not isinstance(new, dict):
            return [f"{where}: was a table, now {new!r}"]
        out = []
        for key, value in old.items():
            if key in UNTIMED:
                continue
            if key not in new:
                out.append(f"{where}.{key}: gone")
            else:
                out += kept(value, new[key], f"{where}.{key}")
        return out
    if isinstance(old, list):
        if not isinstance(new, list) or len(new) != len(old):
            return [f"{where}: was {old!r}, now {new!r}"]
        return [d for i, (a, b) in enumerate(zip(old, new, strict=True))
                for d in kept(a, b, f"{where}[{i}]")]
    if isinstance(old, float) and isinstance(new, float) and not isinstance(new, bool):
        close = math.isclose(old, new, rel_tol=1e-12, abs_tol=1e-15)
        return [] if close else [f"{where}: was {old!r}, now {new!r}"]
    same = old == new and type(old) is type(new)
    return [] if same else [f"{where}: was {old!r}, now {new!r}"]


def test_kept_sees_a_changed_a_missing_and_a_retyped_field():
    old = {"a": 1.0, "b": [1, 2], "c": {"d": "x"}, "seconds": 3.0}
    assert kept(old, {**old, "e": 5, "seconds": 9.0}) == []
    assert kept(old, {**old, "a": 1.0 + 1e-9}) == [".a: was 1.0, now 1.000000001"]
    assert kept(old, {"a": 1.0, "b": [1, 2]}) == [".c: gone"]
    assert kept(old, {**old, "b": [1, 2.0]}) == [".b[1]: was 2, now 2.0"]


def test_the_study_summary_keeps_its_fields(tmp_path):
    run_study(StudyConfig.from_mapping({**QUICK, "output": tmp_path / "study"}))
    new = json.loads((tmp_path / "study" / "summary.json").read_text())
    assert kept(json.loads((BEFORE / "study_summary.json").read_text()), new) == []


def test_the_machining_records_keep_their_fields(tmp_path, rs274, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(BEFORE / "program.ngc", "p.ngc")
    assert main(["nc", "p.ngc", "--output", "nc", "--quiet"]) == 0
    new = json.loads(Path("nc/summary.json").read_text())
    assert kept(json.loads((BEFORE / "nc_summary.json").read_text()), new) == []
    old_rows = (BEFORE / "nc_trajectory.csv").read_text().splitlines()
    new_rows = Path("nc/trajectory.csv").read_text().splitlines()
    width = len(old_rows[0].split(","))  # columns may be added after the old ones (feed)
    assert new_rows[0].split(",")[:width] == old_rows[0].split(",")
    assert len(new_rows) == len(old_rows)
    table = [[float(v) for v in row.split(",")] for row in old_rows[1:]]
    assert kept(table, [[float(v) for v in row.split(",")[:width]]
                        for row in new_rows[1:]]) == []


def test_the_search_records_keep_their_fields(tmp_path):
    settings = Task(resolution=0.005, scan_step=0.02, collision=False,
                                      samples=41, stiffness_spacing=0.1)
    cfg = opt.SearchConfig(method="nsga2", evaluations=12, population=6, seed=3,
                           task=settings)
    path = tmp_path / "results.jsonl"
    opt.search(cfg, path, opt.serial_runner(cfg))
    old = [json.loads(line) for line in (BEFORE / "optimize_results.jsonl").open()]
    new = [json.loads(line) for line in path.open()]
    old[0]["search"], new[0]["search"] = (json.loads(r[0]["search"]) for r in (old, new))
    assert kept(old, new) == []


#: 0.3.0's URDF and SRDF carried xacro's banner naming the folder the xacro ran from (since
#: 0.4.0 it names the file alone), so their digests and design.json's own hash differ; the
#: MJCF's too, since MuJoCo's world is ``ground`` and its tubes capsules (issue 30)
PLACE_BOUND = ("pmwm.urdf", "pmwm.srdf", "pmwm.xml")


def _tree(text: str):
    """An XML text as nested (tag, attributes, children), comments and layout aside."""
    def walk(el):
        return [el.tag, dict(el.attrib), [walk(c) for c in el]]
    return walk(ET.fromstring(text.encode()))


def _states(text: str) -> dict:
    return {s.get("name"): {j.get("name"): float(j.get("value")) for j in s.iter("joint")}
            for s in ET.fromstring(text.encode()).iter("group_state")}


def test_the_bundles_design_keeps_its_fields(tmp_path):
    """The same description, with what issue 30 added: the root ``ground`` above base_link
    (the rest of the URDF as it was), and in the SRDF the passive joints of each state and
    a group of every joint (every old joint value kept)."""
    assert main(["export", "--case", "III", "--output", str(tmp_path / "b")]) == 0
    new = json.loads((tmp_path / "b" / "design.json").read_text())
    old = json.loads((BEFORE / "export_design.json").read_text())
    for meta in (old, new):
        del meta["design_sha256"]
        for name in PLACE_BOUND:
            del meta["files"][name]
    assert kept(old, new) == []
    made = (tmp_path / "b" / "pmwm.urdf").read_text()
    assert _tree(rooted_at_base(made)) == _tree((BEFORE / "export_pmwm.urdf").read_text())
    made = (tmp_path / "b" / "pmwm.srdf").read_text()
    before = (BEFORE / "export_pmwm.srdf").read_text()
    assert kept(_states(before), _states(made)) == []
    old_rest, new_rest = (_tree(t)[2] for t in (before, made))
    assert [e for e in old_rest if e[0] != "group_state"] == \
        [e for e in new_rest if e[0] != "group_state" and e[1].get("name") != WHOLE_GROUP]
