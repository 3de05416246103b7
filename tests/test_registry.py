from pathlib import Path

import numpy as np

import pmwm_pin


def test_example_robot_data_loads_the_same_model(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    import example_robot_data

    names = pmwm_pin.register_with_example_robot_data()
    assert names == ["pmwm_I", "pmwm_II", "pmwm_III"]
    ours = pmwm_pin.load("II")
    theirs = example_robot_data.load("pmwm_II")
    assert list(theirs.model.names) == list(ours.model.names)
    for a, b in zip(theirs.model.jointPlacements, ours.model.jointPlacements, strict=True):
        assert a.isApprox(b, 1e-14)
    assert np.array_equal(theirs.q0, ours.q0)
    robot, q0, urdf_path, srdf_path = example_robot_data.load_full("pmwm_III")
    assert np.array_equal(q0, pmwm_pin.load("III").q0)
    assert Path(urdf_path).read_text() == robot.urdf
    assert Path(srdf_path).parent == tmp_path / "pmwm_pin"
    # the cache is named by content: a stale file of another version is not taken
    assert Path(urdf_path).name.startswith("pmwm_III-") and urdf_path.endswith(".urdf")
    Path(urdf_path).write_text("<robot name='damaged'/>")  # a cached file is checked
    again = example_robot_data.load_full("pmwm_III")[2]
    assert again == urdf_path and Path(again).read_text() == robot.urdf
