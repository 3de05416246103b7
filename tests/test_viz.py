"""meshcat scenes: the viewer's server lifetime, the static page rendered by headless Chromium."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pmwm_pin.model.joints import COLUMN
from pmwm_pin.outputs import viz


def screenshot(chromium, page, png, budget_ms, profile):
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                    "--disable-background-networking", "--disable-component-update",
                    "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
                    "--window-size=900,700", f"--virtual-time-budget={budget_ms}",
                    f"--screenshot={png}", f"file://{page}"],
                   check=True, capture_output=True, timeout=120)
    import matplotlib.image as mpimg

    return (mpimg.imread(png)[..., :3] * 255).astype(int)


def coloured(rgb):
    """Pixels of the robot's saturated materials (the background is white to light grey)."""
    return (rgb.max(axis=2) - rgb.min(axis=2)) > 60


@pytest.fixture(scope="module")
def page(robots, tmp_path_factory):
    folder = tmp_path_factory.mktemp("viz")
    viewer, qs = viz.screw_motion_scene(robots["II"], depth=1.3466, samples=41, frames=True)
    try:
        path = viewer.save_html(folder / "scene.html")
    finally:
        viewer.close()
    return path, qs


def test_static_page_renders_the_robot_and_animates(chromium, page, tmp_path):
    path, qs = page
    assert path.stat().st_size > 500_000  # meshes and animation are inside
    first = screenshot(chromium, path, tmp_path / "a.png", 1200, tmp_path / "p1")
    later = screenshot(chromium, path, tmp_path / "b.png", 3200, tmp_path / "p2")
    share = coloured(first).mean()
    assert 0.015 < share < 0.6, share
    # the housings' blue is there
    blue = (first[..., 2] > first[..., 0] + 60) & (first[..., 2] > 120)
    assert blue.sum() > 1500
    # the animation moved the robot between the two frames
    changed = (np.abs(first - later).sum(axis=2) > 30).mean()
    assert changed > 0.002, changed


def test_viewer_extras_and_lifetime(robots):
    robot = robots["II"]
    with viz.Viewer(robot) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        proc = viewer.server_process
        assert proc.poll() is None
        viewer.show_closure_frames()
        viewer.show_cylinder(1.35)
        viewer.show_path(np.column_stack([np.zeros(5), np.zeros(5), np.linspace(1, 2, 5)]))
        from pmwm_pin.analysis import workspace as ws

        sweep = ws.sweep(robot, spacing=0.08, collision=False)
        viewer.show_workspace(sweep, colour_by="binding")
        viewer.show_workspace(sweep, colour_by="singularity")
        with pytest.raises(ValueError, match="colour_by"):
            viewer.show_workspace(sweep, colour_by="mass")
        assert viewer.highlight_collisions() == []
        q = robot.q0.copy()
        q[robot.q_index[COLUMN["leg1_sy"]]] = -0.7
        viewer.display(q)
        hits = viewer.highlight_collisions()
        assert {"central_tube", "leg1_housing"} <= {h.link1 for h in hits} | {h.link2
                                                                              for h in hits}
        viewer.animate(np.repeat(robot.q0[None], 3, axis=0))
    assert proc.poll() is not None


def serving_view():
    """``pmwm view`` started in a process, once it prints its address."""
    proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", "view", "--case", "II",
                             "--samples", "11"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.time() + 120
    line = ""
    while time.time() < deadline and "meshcat: http" not in line:
        line = proc.stdout.readline()
        assert line or proc.poll() is None, proc.stderr.read()
    assert "meshcat: http://127.0.0.1:" in line
    return proc


def test_pmwm_view_serves_until_interrupted(meshcat_servers):
    before = meshcat_servers()
    proc = serving_view()
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0
    time.sleep(0.5)
    assert meshcat_servers() <= before


def test_pmwm_view_html(tmp_path):
    out = tmp_path / "v.html"
    res = subprocess.run([sys.executable, "-m", "pmwm_pin.cli", "view", "--case", "III",
                          "--samples", "11", "--html", str(out)], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    assert out.read_text().startswith("<!DOCTYPE html>") or "<html" in out.read_text()[:500]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.html"]
    assert res.stdout.strip() == f"wrote {out}"  # no address of a server that is gone


def test_pmwm_view_stops_its_server_on_sigterm(meshcat_servers):
    before = meshcat_servers()
    proc = serving_view()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143
    assert proc.stderr.read().strip().splitlines()[-1] == "pmwm: terminated"
    time.sleep(0.5)
    assert meshcat_servers() <= before
