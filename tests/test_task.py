"""The task settings: one object, validated from its own description, taken by every command."""

import json
import math
from dataclasses import fields

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pmwm_pin import InvalidInput
from pmwm_pin.cli import main
from pmwm_pin.cli.parser import build_parser
from pmwm_pin.task import DEFAULT_TASK, Task, helix, helix_length, task_fields
from pmwm_pin.tasks import optimize as opt
from pmwm_pin.tasks.study import StudyConfig


def test_defaults_are_the_papers_task():
    assert (DEFAULT_TASK.radius, DEFAULT_TASK.height) == (0.3, 0.4)
    assert (DEFAULT_TASK.force, DEFAULT_TASK.turns, DEFAULT_TASK.samples) == (1e4, 2.0, 401)
    assert len(helix(1.0)) == DEFAULT_TASK.samples
    assert helix_length() == pytest.approx(math.hypot(2 * math.pi * 0.3 * 2, 0.4), rel=1e-15)


@pytest.mark.parametrize("f", fields(Task), ids=lambda f: f.name)
def test_a_value_beyond_a_setting_s_bounds_is_refused_by_name(f):
    bounds = f.metadata["bounds"]
    bad = "yes" if bounds is None else bounds[1] * 2 + 1
    with pytest.raises(InvalidInput, match=rf"^{f.name}: "):
        Task(**{f.name: bad})
    if bounds is not None and f.type == "float" and not f.metadata["closed"]:
        with pytest.raises(InvalidInput, match=rf"^{f.name}: "):
            Task(**{f.name: bounds[0]})  # the excluded lower bound


def test_an_unknown_setting_is_refused_with_the_valid_ones():
    with pytest.raises(InvalidInput, match="unknown; valid: collision, "):
        Task.from_mapping({"radious": 0.3})


@given(st.floats(0.05, 1.0), st.integers(2, 2000), st.booleans())
def test_changed_names_exactly_the_settings_that_differ(radius, samples, collision):
    task = Task(radius=radius, samples=samples, collision=collision)
    expect = {k: v for k, v in (("radius", radius), ("samples", samples),
                                ("collision", collision)) if getattr(DEFAULT_TASK, k) != v}
    assert task.changed() == expect
    assert Task.from_mapping(task.as_json()) == task


@pytest.mark.parametrize("command", ["study", "optimize", "nc"])
def test_each_command_takes_its_settings_as_flags(command):
    parser = build_parser().commands[command]
    dests = {a.dest for a in parser.flags if a.dest.startswith("task_")}
    assert dests == {f"task_{f.name}" for f in task_fields(command)}
    for action in parser.flags:
        if action.dest.startswith("task_") and action.option_strings[0] != "--no-collision":
            f = next(f for f in fields(Task) if f"task_{f.name}" == action.dest)
            assert f.metadata["help"] in action.help
            assert f"default {getattr(DEFAULT_TASK, f.name):g}" in action.help


def test_a_flag_out_of_range_is_one_line_naming_it(tmp_path, capsys):
    assert main(["study", "--radius", "3", "--output", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmwm: error: radius: must be positive and at most 2") and \
        len(err.splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_a_study_file_sets_the_task_and_the_flags_win(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text('cases = ["II"]\nradius = 0.25\nsigma_threshold = 0.04\nturns = 3\n')
    cfg = StudyConfig.from_file(toml, turns=1.5)
    assert cfg.task == Task(radius=0.25, sigma_threshold=0.04, turns=1.5)


def test_a_search_fingerprint_keeps_0_3s_form_and_names_what_changed():
    base = json.loads(opt.SearchConfig().fingerprint())["settings"]
    assert base == {"resolution": 0.001, "scan_step": 0.01, "collision": True, "force": 1e4,
                    "samples": 401, "stiffness_spacing": 0.05}
    other = json.loads(opt.SearchConfig(task=Task(radius=0.28)).fingerprint())["settings"]
    assert other == {**base, "radius": 0.28}


def test_the_winner_is_studied_with_the_searchs_settings(tmp_path, monkeypatch):
    from pmwm_pin.tasks.optimize import outcome

    seen = []
    monkeypatch.setattr("pmwm_pin.tasks.study.run_study", lambda config, **_: seen.append(config))
    task = Task(resolution=0.005, scan_step=0.02, collision=False, samples=41,
                stiffness_spacing=0.1, radius=0.28)
    cfg = opt.SearchConfig(method="lhs", evaluations=4, seed=2, task=task)
    result = opt.search(cfg, tmp_path / "results.jsonl", opt.serial_runner(cfg))
    assert result.best is not None
    outcome.write_outputs(cfg, result, tmp_path, study=True)
    assert [c.task for c in seen] == [task]
    assert json.loads((tmp_path / "summary.json").read_text())["task"] == task.as_json()


def test_pmwm_nc_takes_its_settings_and_records_them(tmp_path, rs274, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.ngc").write_text("G21 G90\nG0 X20\nG1 X0 F600\nM2\n")
    runs = {}
    for rapid in (0.5, 0.1):
        out = f"nc{rapid}"
        assert main(["nc", "p.ngc", "--output", out, "--quiet", "--no-collision",
                     "--rapid", str(rapid), "--sigma-threshold", "0.04"]) == 0
        runs[rapid] = json.loads((tmp_path / out / "summary.json").read_text())
    for rapid, s in runs.items():
        assert s["task"] == Task(rapid=rapid, collision=False, sigma_threshold=0.04).as_json()
    # the 20 mm rapid is programmed at the rapid speed: 5x slower, 0.16 s more
    extra = runs[0.1]["programmed_time_s"] - runs[0.5]["programmed_time_s"]
    assert extra == pytest.approx(0.02 / 0.1 - 0.02 / 0.5, rel=1e-9)
