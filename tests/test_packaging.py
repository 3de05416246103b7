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


def test_one_version_in_the_package_the_changelog_and_the_command():
    """``pmwm --version``, ``pmwm_pin.__version__``, pyproject and the newest release of
    CHANGELOG.md say the same version."""
    import re

    import pmwm_pin

    project = re.search(r'^version = "([^"]+)"$', (ROOT / "pyproject.toml").read_text(),
                        re.MULTILINE).group(1)
    released = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - \d{4}-\d{2}-\d{2}$",
                          (ROOT / "CHANGELOG.md").read_text(), re.MULTILINE)
    out = subprocess.run([sys.executable, "-m", "pmwm_pin.cli", "--version"],
                         capture_output=True, text=True, check=True, timeout=120).stdout
    assert out.strip() == f"pmwm {pmwm_pin.__version__}"
    assert pmwm_pin.__version__ == project == released[0]
    assert released == sorted(released, key=lambda v: tuple(map(int, v.split("."))),
                              reverse=True)
