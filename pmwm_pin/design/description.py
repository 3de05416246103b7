"""The PMWM description: xacro -> URDF and SRDF strings, the loop-closure declaration, files.

The xacro sources live in ``description/`` at the project's root. Rendering goes through the
``xacro`` package with the mappings of :meth:`Design.xacro_args`, so the API and the ``xacro``
command line give the same XML. Rendered strings are cached per design (a :class:`Design` is
hashable).
"""

from __future__ import annotations

import functools
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from pmwm_pin.design.calibration import Calibration
from pmwm_pin.design.parameters import Design
from pmwm_pin.exceptions import DescriptionError
from pmwm_pin.support.files import write_atomic

#: Folder holding ``pmwm.urdf.xacro``, ``pmwm.srdf.xacro`` and ``meshes/``: ``assets/`` in the
#: installed package (a wheel), else ``description/`` at the project's root (editable install).
_PACKAGE = Path(__file__).resolve().parent.parent  # pmwm_pin/
DESCRIPTION_DIR = next((d for d in (_PACKAGE / "assets", _PACKAGE.parent / "description")
                        if (d / "pmwm.urdf.xacro").is_file()), _PACKAGE.parent / "description")
URDF_XACRO = DESCRIPTION_DIR / "pmwm.urdf.xacro"
SRDF_XACRO = DESCRIPTION_DIR / "pmwm.srdf.xacro"
MESH_DIR = DESCRIPTION_DIR / "meshes"


@dataclass(frozen=True)
class LoopClosure:
    """One ``<loop_closure>`` of the description: ``frame1`` coincides with ``frame2``.

    Attributes:
        name: name of the loop (``leg1_loop``).
        kind: ``"6D"`` (placement) or ``"3D"`` (position only).
        frame1: link on the open end of the leg (``leg1_end``).
        frame2: link fixed on the platform (``platform_p1``).
    """

    name: str
    kind: str
    frame1: str
    frame2: str


def _render(path: Path, design: Design, mesh_dir: str | None = None,
            calibration: Calibration | None = None) -> str:
    import xacro

    if not path.is_file():
        raise DescriptionError(f"description source not found: {path}")
    mappings = dict(design.xacro_args() if calibration is None
                    else calibration.xacro_args(design))
    if mesh_dir is not None:
        mappings["mesh_dir"] = mesh_dir
    from pmwm_pin.support.processes import signals_deferred

    try:  # xacro turns a Ctrl-C inside it into an error of its own: the signal waits
        with signals_deferred():
            doc = xacro.process_file(str(path), mappings=mappings)
    except Exception as exc:  # xacro raises bare Exceptions and XacroExceptions
        raise DescriptionError(f"xacro failed on {path.name}: {exc}") from exc
    # xacro's banner names the source by its absolute path: by its name instead, so that a
    # description (a bundle's) is the same bytes from any checkout or install
    return doc.toprettyxml(indent="  ").replace(str(path), path.name, 1)


@functools.lru_cache(maxsize=32)
def urdf(design: Design | None = None, mesh_dir: str | None = None,
         calibration: Calibration | None = None) -> str:
    """URDF of ``design`` (default: case II) as a string.

    Mesh paths are absolute (the package's meshes) unless ``mesh_dir`` gives the prefix of
    every mesh file name (``"meshes"`` for paths relative to the URDF's folder).
    ``calibration``: the design as built (:class:`~pmwm_pin.design.calibration.Calibration`:
    per-leg joint centres, length offsets, wrist lengths and zeros); default the drawing.
    """
    return _render(URDF_XACRO, design or Design.case("II"), mesh_dir, calibration)


@functools.lru_cache(maxsize=32)
def srdf(design: Design | None = None) -> str:
    """SRDF of ``design``: actuated group, reference configurations, disabled pairs."""
    return _render(SRDF_XACRO, design or Design.case("II"))


def loop_closures(urdf_xml: str) -> tuple[LoopClosure, ...]:
    """The ``<loop_closure>`` declarations of a URDF string, in document order."""
    try:
        root = ET.fromstring(urdf_xml.encode())
    except ET.ParseError as exc:
        raise DescriptionError(f"URDF is not well-formed XML: {exc}") from exc
    loops = []
    for el in root.iter("loop_closure"):
        try:
            loop = LoopClosure(el.attrib["name"], el.attrib.get("type", "6D"),
                               el.attrib["frame1"], el.attrib["frame2"])
        except KeyError as exc:
            raise DescriptionError(f"<loop_closure> lacks attribute {exc}") from None
        if loop.kind not in ("6D", "3D"):
            raise DescriptionError(f"loop {loop.name}: type {loop.kind!r} is not 6D or 3D")
        loops.append(loop)
    return tuple(loops)


#: The root link above {0} (z up, so that gravity at -9.81 m/s² along the root's z is right)
#: and its fixed joint to ``base_link``; pmwm_pin's own model is rooted at {0} without them.
GROUND_LINK, GROUND_JOINT = "ground", "ground_mount"


def rooted_at_base(urdf_xml: str) -> str:
    """``urdf_xml`` without the ``ground`` root and its joint: the tree rooted at {0}.

    The description's root ``ground`` carries the mount tilt for tools that read gravity
    along the root's z; pmwm_pin computes in the base frame {0} (``base_link``, Pinocchio's
    universe) and takes gravity from the ``world`` frame. A URDF already rooted at
    ``base_link`` is returned as it is.
    """
    try:
        root = ET.fromstring(urdf_xml.encode())
    except ET.ParseError as exc:
        raise DescriptionError(f"URDF is not well-formed XML: {exc}") from exc
    found = _ground_of(root)
    if found is None:
        return urdf_xml
    for element in found:
        root.remove(element)
    return ET.tostring(root, encoding="unicode")


def _ground_of(root: ET.Element) -> tuple[ET.Element, ET.Element] | None:
    """The ``ground`` link and its joint to ``base_link``; None if the URDF has neither."""
    links = root.findall(f"link[@name='{GROUND_LINK}']")
    joints = root.findall(f"joint[@name='{GROUND_JOINT}']")
    if not links + joints:
        return None
    ends = [j.find(f"parent[@link='{GROUND_LINK}']") for j in joints] + \
        [j.find("child[@link='base_link']") for j in joints]
    if len(links) != 1 or len(joints) != 1 or None in ends:
        raise DescriptionError(f"the URDF's {GROUND_LINK!r} root is not one link fixed to "
                               f"base_link by the joint {GROUND_JOINT!r}")
    return links[0], joints[0]


def reference_states(srdf_xml: str) -> dict[str, dict[str, float]]:
    """Named ``<group_state>`` entries of an SRDF: ``{state: {joint: value}}`` (SI)."""
    root = ET.fromstring(srdf_xml.encode())
    return {
        gs.attrib["name"]: {j.attrib["name"]: float(j.attrib["value"]) for j in gs.iter("joint")}
        for gs in root.iter("group_state")
    }


def write_urdf(design: Design, path: str | os.PathLike) -> Path:
    """Render ``design`` and write its URDF to ``path`` atomically; returns the path."""
    return write_atomic(path, urdf(design))
