"""The design study end to end at reduced resolution, its files, and its config."""

import json
import math
import re

import numpy as np
import pytest

import pmwm_pin
from pmwm_pin import InvalidInput
from pmwm_pin.analysis.screw import screw_motion
from pmwm_pin.cli import main
from pmwm_pin.support.folders import write_manifest
from pmwm_pin.task import helix
from pmwm_pin.tasks.study import StudyConfig, run_study

QUICK = {"samples": 61, "resolution": 0.004, "sweep_spacing": 0.06, "figure_spacing": 0.03}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("s") / "study"
    report = run_study(StudyConfig.from_mapping({**QUICK, "output": out}), progress=False)
    return out, report, json.loads((out / "summary.json").read_text())


def test_summary_has_the_documented_shape(study):
    _, _, s = study
    assert set(s) == {"cases", "comparison", "task"}
    assert s["task"] == StudyConfig.from_mapping(QUICK).task.as_json()
    assert list(s["cases"]) == ["I", "II", "III"]
    for name, c in s["cases"].items():
        assert isinstance(c["design"], dict) and c["design"]["r_B"] > 0
        assert isinstance(c["meets_desired_workspace"], bool)
        if c["meets_desired_workspace"]:
            lo, hi = c["depth_band"]
            assert lo < c["working_depth"] < hi
            m = c["screw_motion"]
            for key in ("peak_leg_force", "rms_leg_force", "peak_wrist_torque"):
                assert isinstance(m[key], float) and m[key] >= 0
            assert set(m["peak_abs_angle"]) == {"spherical", "universal", "central"}
        else:
            assert c["depth_band"] is None and "screw_motion" not in c, name
    for name in ("II", "III"):
        dyn = s["cases"][name]["dynamics"]
        assert dyn["feed"] == 0.1
        parts = dyn["peak_leg_force"]
        assert parts["process"] == pytest.approx(
            s["cases"][name]["screw_motion"]["peak_leg_force"], rel=1e-6)
        assert parts["gravity"] > 100 and parts["inertial"] > 0
    assert "dynamics" not in s["cases"]["I"] and "stiffness" not in s["cases"]["I"]
    for name in ("II", "III"):
        st = s["cases"][name]["stiffness"]
        assert 1e-5 < st["max_deflection"] < 0.05 and st["min_stiffness"] > 1e5
    x = s["comparison"]["II_vs_III_peak_leg_force_percent_less"]
    m2 = s["cases"]["II"]["screw_motion"]["peak_leg_force"]
    m3 = s["cases"]["III"]["screw_motion"]["peak_leg_force"]
    assert x == pytest.approx(100 * (m3 - m2) / m3)
    assert x > 0  # the paper's direction: case II needs less


def test_files_and_figures_are_real(study):
    import matplotlib.image as mpimg

    out, report, _ = study
    assert report == out / "report.md"
    for name in ("workspace_I", "workspace_II", "workspace_III", "joints_II", "joints_III",
                 "efforts", "motors", "dynamics_II", "dynamics_III", "stiffness_II",
                 "stiffness_III"):
        img = mpimg.imread(out / "figures" / f"{name}.png")
        colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
        assert img.shape[0] > 400 and len(colours) > 50, name
    for case in ("I", "II", "III"):
        import pinocchio as pin

        model = pin.buildModelFromXML((out / "urdf" / f"pmwm_{case}.urdf").read_text())
        assert model.nq == 24
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 11 and 'src="figures/' not in html
    assert oct((out / "summary.json").stat().st_mode & 0o777) in ("0o644", "0o664")


def test_report_numbers_are_the_summary_numbers(study):
    out, _, s = study
    md = (out / "report.md").read_text()
    results = md.split("## Results", 1)[1].split("##", 1)[0]  # the results table only
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in results.splitlines() if re.match(r"\| (I|II|III) \|", line)}
    assert set(rows) == {"I", "II", "III"}
    for name, c in s["cases"].items():
        row = rows[name]
        if not c["meets_desired_workspace"]:
            assert row[0] == "no"
            continue
        m = c["screw_motion"]
        lo, hi = c["depth_band"]
        assert row[1] == f"{lo * 1e3:.1f} – {hi * 1e3:.1f}"
        assert row[2] == f"{c['working_depth'] * 1e3:.1f}"
        assert row[3] == f"{m['peak_leg_force'] / 1e3:.2f}"
        assert row[4] == f"{m['rms_leg_force'] / 1e3:.2f}"
        assert row[6] == f"{math.degrees(m['peak_abs_angle']['spherical']):.2f}"
    pct = s["comparison"]["II_vs_III_peak_leg_force_percent_less"]
    assert f"{pct:.1f} % less peak leg force" in md
    assert "Case I does not meet the desired workspace; the paper says it does not: agrees" in md


def test_screw_motion_efforts_are_eq_12_and_pass_virtual_work(robots, study):
    _, _, s = study
    robot = robots["II"]
    depth = s["cases"]["II"]["working_depth"]
    m = screw_motion(robot, depth, samples=61)
    assert np.allclose(m.points, helix(depth, samples=61))
    assert m.points[0] == pytest.approx([0.3, 0.0, depth - 0.2])
    assert m.points[-1] == pytest.approx([0.3, 0.0, depth + 0.2])
    assert m.peak_leg_force == pytest.approx(s["cases"]["II"]["screw_motion"]["peak_leg_force"],
                                             rel=1e-12)
    rng = np.random.default_rng(0)
    for k in (0, 17, 42, 60):
        q = m.q[k]
        assert np.allclose(m.efforts[k], robot.actuator_efforts(q, m.wrench), rtol=1e-12)
        a = robot.joints_from_q(q)[pmwm_pin.model.joints.ACTUATED_COLUMNS]
        da = rng.normal(size=6) * 1e-6
        plus = robot.forward_kinematics(a + da, check_limits=False).pose
        minus = robot.forward_kinematics(a - da, check_limits=False).pose
        import pinocchio as pin

        dxi = np.concatenate([plus.translation - minus.translation,
                              pin.log3(plus.rotation @ minus.rotation.T)]) / 2
        assert m.efforts[k] @ da == pytest.approx(m.wrench @ dxi, abs=1e-9)


def test_a_failed_study_leaves_the_previous_one(tmp_path, monkeypatch):
    out = tmp_path / "study"
    out.mkdir()
    (out / "report.md").write_text("previous")
    write_manifest(out, "study", ["report.md"])  # a study pmwm made
    import pmwm_pin.tasks.study as st

    def boom(*_args, **_kw):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(st.run, "run_case", boom)
    with pytest.raises(RuntimeError, match="interrupted"):
        run_study(StudyConfig.from_mapping({**QUICK, "output": out, "cases": ["II"]}),
                  progress=False)
    assert (out / "report.md").read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]
    assert sorted(p.name for p in out.iterdir()) == [".pmwm-manifest.json", "report.md"]


def test_config_files(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text('cases = ["II"]\nforce = 5000.0\nsamples = 11\n'
                    '[designs.wide]\ncase = "III"\nr_B = 0.55\n')
    cfg = StudyConfig.from_file(toml, output=str(tmp_path / "o"))
    assert list(cfg.designs) == ["II", "wide"]
    assert cfg.designs["wide"].r_B == 0.55 and cfg.designs["wide"].l_min == 1.2
    assert cfg.task.force == 5000.0 and cfg.task.samples == 11 and cfg.output == tmp_path / "o"
    yml = tmp_path / "s.yaml"
    yml.write_text("cases: [I]\nturns: 3\n")
    assert StudyConfig.from_file(yml).task.turns == 3
    bad = tmp_path / "b.toml"
    bad.write_text("forse = 3\n")
    with pytest.raises(InvalidInput, match="forse"):
        StudyConfig.from_file(bad)
    bad.write_text("force = -3\n")
    with pytest.raises(InvalidInput, match="force"):
        StudyConfig.from_file(bad)
    bad.write_text("[designs.x]\nr_b = 3\n")
    with pytest.raises(pmwm_pin.InvalidDesign, match="r_b"):
        StudyConfig.from_file(bad)
    bad.write_text("not = [toml\n")
    with pytest.raises(InvalidInput, match="not valid"):
        StudyConfig.from_file(bad)
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(InvalidInput, match="expected a .toml"):
        StudyConfig.from_file(tmp_path / "x.json")
    with pytest.raises(InvalidInput, match="cannot read"):
        StudyConfig.from_file(tmp_path / "missing.toml")


def test_cli_study_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "b.toml"
    bad.write_text("forse = 3\n")
    assert main(["study", "--config", str(bad), "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "forse" in err
    assert main(["study", "--cases", "IV", "--output", str(tmp_path / "o")]) == 2
    assert "IV" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def _bar_states(err: str, desc: str) -> list[tuple[int, int]]:
    return [(int(a), int(b)) for a, b in re.findall(rf"{desc}[^\r\n]*?(\d+)/(\d+)", err)]


def test_progress_bars_count_the_work_truly(tmp_path, capsys):
    from pmwm_pin.analysis import workspace as ws

    ws.desired_fit(pmwm_pin.load("II", q0="reference"), collision=False, resolution=0.004,
                   progress=True)
    states = _bar_states(capsys.readouterr().err, "desired fit II")
    assert states and states[-1][0] == states[-1][1] and all(n <= t for n, t in states)
    run_study(StudyConfig.from_mapping({**QUICK, "output": tmp_path / "s", "cases": ["I", "II"],
                                        "collision": False}), progress=True)
    states = _bar_states(capsys.readouterr().err, "study")
    # 7 steps a design, the total fixed: case I (no band) skips its last 3 at once
    assert states[-1] == (14, 14) and {t for _, t in states} == {14}
    jumps = [b[0] - a[0] for a, b in zip(states, states[1:], strict=False)]
    assert all(j >= 0 for j in jumps) and max(jumps) == 4


def test_the_study_folder_lists_what_it_made(study):
    out, _, _ = study
    manifest = json.loads((out / ".pmwm-manifest.json").read_text())
    made = {str(p.relative_to(out)) for p in out.rglob("*")} - {".pmwm-manifest.json"}
    assert made == set(manifest["entries"]) and "report.md" in made


SINGULARITY_KEYS = {"threshold", "min_sigma_parallel_desired", "min_sigma_serial_desired",
                    "singular_points_desired", "singular_points_workspace",
                    "where_min_parallel", "where_min_serial"}


def test_singularity_fields_agree_with_an_independent_sweep_and_evaluation(study, robots):
    from pmwm_pin.analysis import workspace as ws

    _, _, s = study
    for name in ("I", "II", "III"):
        sg = s["cases"][name]["singularity"]
        assert SINGULARITY_KEYS <= set(sg)
        sweep = ws.sweep(robots[name], spacing=QUICK["sweep_spacing"], collision=False)
        ev = sweep.evaluation
        assert sg["singular_points_workspace"] == int((ev.singular & ev.reachable).sum())
        prob = ws.Problem.from_robot(robots[name])
        got = ws.evaluate(prob, np.array([sg["where_min_parallel"], sg["where_min_serial"]]))
        assert got.sigma_parallel[0] == pytest.approx(sg["min_sigma_parallel_desired"], abs=1e-9)
        assert got.sigma_wrist[1] == pytest.approx(sg["min_sigma_serial_desired"], abs=1e-9)
        # the smallest values lie in the cylinder, and no sample of it is below a random one
        zc = sg["depth"]
        for p in (sg["where_min_parallel"], sg["where_min_serial"]):
            assert math.hypot(p[0], p[1]) <= 0.3 + 1e-9 and abs(p[2] - zc) <= 0.2 + 1e-9
        rng = np.random.default_rng(1)
        r, a = 0.3 * np.sqrt(rng.uniform(0, 1, 300)), rng.uniform(0, 2 * np.pi, 300)
        pts = np.column_stack([r * np.cos(a), r * np.sin(a), zc + rng.uniform(-0.2, 0.2, 300)])
        other = ws.evaluate(prob, pts)
        assert other.sigma_parallel.min() >= sg["min_sigma_parallel_desired"] - 2e-3
        assert other.sigma_wrist.min() >= sg["min_sigma_serial_desired"] - 2e-3
        if sg["singular_points_desired"] == 0:
            assert sg["min_sigma_parallel_desired"] >= sg["threshold"]
            assert sg["min_sigma_serial_desired"] >= sg["threshold"]


def test_motor_torques_are_the_dynamics_through_the_drives(study, robots):
    from pmwm_pin.analysis.screw import screw_dynamics
    from pmwm_pin.model import drives

    _, _, s = study
    for name in ("II", "III"):
        c = s["cases"][name]
        robot = robots[name]
        dyn = screw_dynamics(robot, c["working_depth"], feed=0.1, samples=QUICK["samples"])
        tau = drives.motor_torques(robot.design, dyn.total)
        peak = c["screw_motion"]["peak_motor_torque"]
        assert peak["legs"] == pytest.approx(np.abs(tau[:, :3]).max(), rel=1e-9)
        assert peak["wrist"] == pytest.approx(np.abs(tau[:, 3:]).max(), abs=1e-9)
        d = robot.design
        factor = d.leg_screw_lead / (2 * math.pi * d.leg_gear_ratio * d.leg_efficiency)
        legs = c["dynamics"]["requirements"]["legs"]
        assert peak["legs"] == pytest.approx(max(r["peak_force"] for r in legs.values())
                                             * factor, rel=1e-9)
    t2 = max(s["cases"]["II"]["screw_motion"]["peak_motor_torque"].values())
    t3 = max(s["cases"]["III"]["screw_motion"]["peak_motor_torque"].values())
    assert s["comparison"]["II_vs_III_peak_motor_torque_percent_less"] == pytest.approx(
        100 * (t3 - t2) / t3)


def test_the_report_stands_beside_the_paper(study):
    out, report, s = study
    text = report.read_text()
    assert "claim by claim" in text and "Fig. 4: II needs 24 % less motor torque" in text
    assert "figures/motors.png" in text and (out / "figures" / "motors.png").stat().st_size
    assert text.index("Meet the desired workspace") < text.index("## Results")
    assert "Fragile fit for design II" in text or not s["cases"]["II"]["fragile"]
    assert text.count("Singularities, over the desired cylinder") == 3  # one per design


def test_figures_with_an_empty_panel_are_refused(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.exceptions import FigureError
    from pmwm_pin.outputs import figures

    fig, axes = plt.subplots(1, 2)
    axes[0].plot([0, 1], [0, 1])
    axes[1].set_title("nothing here")
    assert figures.empty_axes(fig) == ["nothing here"]
    with pytest.raises(FigureError, match="nothing here"):
        figures.save_figure(fig, tmp_path / "f.png")
    assert list(tmp_path.iterdir()) == []


def test_workspace_sections_have_area(robots):
    from pmwm_pin.outputs import figures

    for name, depth in (("II", 1.347), ("I", 1.106)):
        depths, secs = figures.section_depths(robots[name], depth, 0.4, n_rays=60)
        assert len(depths) >= 3 and all(sec.area > 0 for sec in secs)
