"""A wheel carries the description, so a non-editable install can load the robot."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_wheel_ships_the_description(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    wheel = next(tmp_path.glob("pmwm_pin-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"pmwm_pin/assets/pmwm.urdf.xacro", "pmwm_pin/assets/pmwm.srdf.xacro"} <= names
    meshes = {n for n in names if n.startswith("pmwm_pin/assets/meshes/") and n.endswith(".stl")}
    expected = {f"pmwm_pin/assets/meshes/{p.name}" for p in (ROOT / "description" / "meshes")
                .glob("*.stl")}
    assert meshes == expected and len(meshes) == 9
    modules = {str(p.relative_to(ROOT)) for p in (ROOT / "pmwm_pin").rglob("*.py")}
    assert modules <= names, sorted(modules - names)  # every subpackage ships
