"""Malformed inputs for the surfaces a user brings files to, and the rule each must keep.

Eight surfaces, at least 30 cases each: damaged bundles (:func:`load_bundle`), NC programs,
CAM CSVs and tool tables (``pmwm nc``), results files (``pmwm optimize`` resuming), study
configurations (``pmwm study --config``), reference tables (``pmwm simulate
--reference``), logs (``pmwm identify fit``). ``tests/test_edges.py`` runs every case;
``tools/fuzz.py --surface NAME`` mutates them at random for as long as it is given.

The rule: the library raises :class:`pmwm_pin.PmwmError` subclasses only (a bundle:
``DescriptionError``); the command line exits 0, 1 (nc: the robot cannot run it; simulate:
the loop diverged) or 2 with one line ``pmwm: error: ...`` on stderr, writes nothing on 2
(its output folder is not created and the working folder is unchanged), and leaves nothing
in the temporary folder.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import random
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

# ---------------------------------------------------------------------------- bundles


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _meta(folder: Path) -> dict:
    return json.loads((folder / "design.json").read_text())


def _put_meta(folder: Path, meta: dict, *, forge: bool = False) -> None:
    """Write design.json; ``forge``: redo its own hash, as a careful hand-editor would."""
    if forge:
        from pmwm_pin.outputs.bundle import _design_hash

        meta["design_sha256"] = _design_hash(meta)
    (folder / "design.json").write_text(json.dumps(meta))


def _rehash(folder: Path, *names: str) -> None:
    """Redo the hashes of ``names`` and of design.json: a damage that the hashes cannot see."""
    meta = _meta(folder)
    for name in names:
        meta["files"][name] = _sha(folder / name)
    _put_meta(folder, meta, forge=True)


def _param(key: str, value, forge: bool) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        meta = _meta(folder)
        meta["parameters"][key] = value
        _put_meta(folder, meta, forge=forge)
    return damage


def _meta_key(key: str, value) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        meta = _meta(folder)
        if value is _DROP:
            meta.pop(key)
        else:
            meta[key] = value
        _put_meta(folder, meta, forge=key != "design_sha256")
    return damage


_DROP = object()


def _write(name: str, data: bytes | str, rehash: bool = False) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        path = folder / name
        path.write_bytes(data.encode() if isinstance(data, str) else data)
        if rehash:
            _rehash(folder, name)
    return damage


def _cut(name: str, rehash: bool = False) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        data = (folder / name).read_bytes()
        (folder / name).write_bytes(data[:len(data) // 2])
        if rehash:
            _rehash(folder, name)
    return damage


def _remove(name: str) -> Callable[[Path], None]:
    return lambda folder: (folder / name).unlink()


def _edit(name: str, old: str, new: str, rehash: bool = False) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        text = (folder / name).read_text()
        (folder / name).write_text(text.replace(old, new))
        if rehash:
            _rehash(folder, name)
    return damage


def _srdf_without_pairs(folder: Path) -> None:
    import re

    path = folder / "pmwm.srdf"
    path.write_text(re.sub(r"<disable_collisions[^>]*/>", "", path.read_text()))
    _rehash(folder, "pmwm.srdf")


def _folder_for(name: str) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        (folder / name).unlink()
        (folder / name).mkdir()
    return damage


def _fifo_for(name: str) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        (folder / name).unlink()
        os.mkfifo(folder / name)
    return damage


_OTHER_ROBOT = ('<?xml version="1.0"?><robot name="arm"><link name="base_link"/>'
                '<link name="tool"/><joint name="j" type="revolute"><parent link="base_link"/>'
                '<child link="tool"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" '
                'effort="1" velocity="1"/></joint></robot>')
_MESH = "meshes/platform.stl"

#: (name, damage) pairs: each is applied to a fresh copy of a good bundle.
BUNDLE_DAMAGES: list[tuple[str, Callable[[Path], None]]] = [
    ("design.json is a list", _write("design.json", "[1, 2]")),
    ("design.json is null", _write("design.json", "null")),
    ("design.json is a number", _write("design.json", "5")),
    ("design.json is a string", _write("design.json", '"pmwm"')),
    ("design.json is not JSON", _write("design.json", "{")),
    ("design.json is empty", _write("design.json", "")),
    ("design.json is not UTF-8", _write("design.json", b"\xff\xfe{\x00")),
    ("design.json is missing", _remove("design.json")),
    ("design.json is a folder", _folder_for("design.json")),
    ("design.json is a FIFO", _fifo_for("design.json")),
    ("no parameters", _meta_key("parameters", _DROP)),
    ("parameters is a list", _meta_key("parameters", [])),
    ("name is a number", _meta_key("name", 5)),
    ("files is a list", _meta_key("files", [])),
    ("a file entry climbs out", _meta_key("files", {"../../x": "0" * 64})),
    ("a file entry is absolute", _meta_key("files", {"/etc/passwd": "0" * 64})),
    ("no hash of its own", _meta_key("design_sha256", _DROP)),
    ("r_B edited", _param("r_B", 0.55, False)),
    ("r_B edited, hash redone", _param("r_B", 0.55, True)),
    ("d6 edited, hash redone", _param("d6", 0.3, True)),
    ("gear ratio edited, hash redone", _param("leg_gear_ratio", 3.0, True)),
    ("r_B not a number, hash redone", _param("r_B", "abc", True)),
    ("r_B negative, hash redone", _param("r_B", -1.0, True)),
    ("an unknown parameter, hash redone", _param("colour", 1.0, True)),
    ("URDF cut", _cut("pmwm.urdf")),
    ("URDF cut, hashes redone", _cut("pmwm.urdf", rehash=True)),
    ("URDF missing", _remove("pmwm.urdf")),
    ("URDF is a folder", _folder_for("pmwm.urdf")),
    ("URDF is a FIFO", _fifo_for("pmwm.urdf")),
    ("URDF effort edited", _edit("pmwm.urdf", 'effort="20000"', 'effort="1"')),
    ("URDF of another robot, hashes redone", _write("pmwm.urdf", _OTHER_ROBOT, rehash=True)),
    ("URDF not UTF-8, hashes redone", _write("pmwm.urdf", b"\xff" * 64, rehash=True)),
    ("SRDF empty", _write("pmwm.srdf", "")),
    ("SRDF empty, hashes redone", _write("pmwm.srdf", "", rehash=True)),
    ("SRDF cut", _cut("pmwm.srdf")),
    ("SRDF without its disabled pairs, hashes redone", _srdf_without_pairs),
    ("SRDF missing", _remove("pmwm.srdf")),
    ("a mesh missing", _remove(_MESH)),
    ("a mesh of garbage", _write(_MESH, b"garbage")),
    ("a mesh of garbage, hashes redone", _write(_MESH, b"\x00" * 300, rehash=True)),
    ("a mesh cut, hashes redone", _cut(_MESH, rehash=True)),
    ("closures.yaml edited", _edit("closures.yaml", "6d", "3d")),
    ("MJCF missing", _remove("pmwm.xml")),
]


def check_bundle(folder: Path) -> str | None:
    """Load a damaged bundle: the reason it breaks the rule, or None (DescriptionError)."""
    import pmwm_pin

    try:
        pmwm_pin.load_bundle(folder, q0="reference")
    except pmwm_pin.DescriptionError as exc:
        return None if str(exc).strip() else "an empty message"
    except BaseException as exc:  # noqa: BLE001 - anything else is the finding
        return f"raised {type(exc).__name__}: {exc}"
    return "loaded without a word"


def mutate_bundle(folder: Path, rng: random.Random) -> str:
    """A random damage to a random file of a bundle (a byte changed, a cut, a removal)."""
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.name != "README.md"
                   and not p.name.startswith(".pmwm"))
    path = rng.choice(files)
    data = path.read_bytes()
    kind = rng.choice(["flip", "cut", "remove", "empty", "append"])
    if kind == "flip" and data:
        k = rng.randrange(len(data))
        data = data[:k] + bytes([data[k] ^ (1 << rng.randrange(8))]) + data[k + 1:]
    elif kind == "cut":
        data = data[:rng.randrange(len(data) + 1)]
    elif kind == "remove":
        path.unlink()
        return f"{kind} {path.relative_to(folder)}"
    elif kind == "empty":
        data = b""
    else:
        data += rng.choice([b"\n<x/>", b"\xff", b"{}"])  # whitespace would change nothing
    if data == path.read_bytes():  # no change (a flip of an empty file): cut it instead
        data = data[:-1] if data else b"x"
    path.write_bytes(data)
    return f"{kind} {path.relative_to(folder)}"


# ---------------------------------------------------------------------------- nc
#: Programs (text, or bytes where the encoding is the point).
NC_PROGRAMS: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("comments only", "(nothing here)\n; nor here\n"),
    ("percent signs only", "%\n%\n"),
    ("end only", "M2\n"),
    ("a feed move without F", "G21\nG1 X10\nM2\n"),
    ("one short move", "G21 F600\nG1 X1\nM2\n"),
    ("a zero-length move", "G21 F600\nG1 X0\nM2\n"),
    ("two points", "G21 F600\nG1 X3\nM2\n"),
    ("F0", "G21 F0\nG1 X1\nM2\n"),
    ("a tiny feed", "G21 F0.000001\nG1 X1\nM2\n"),
    ("a huge feed", "G21 F100000000\nG1 X1\nM2\n"),
    ("far beyond reach", "G21 F600\nG1 X100000\nM2\n"),
    ("an exponent (not G-code)", "G21 F600\nG1 X1e7\nM2\n"),
    ("a semicolon inside a comment", "G21 F600\nG1 X10 (depth; pass 1)\nM2\n"),
    ("a 250-character line", "G21 F600\nG1 X1 (" + "x" * 240 + ")\nM2\n"),
    ("Latin-1 in a comment", b"G21 F600\nG1 X1 (Fr\xe4sen)\nM2\n"),
    ("a byte-order mark", "\ufeffG21 F600\nG1 X1\nM2\n"),
    ("binary", b"\x00\x01\x02\xff\xfe"),
    ("an arc", "G21 F600\nG2 X10 Y0 R5\nM2\n"),
    ("an arc whose radius does not fit", "G21 F600\nG2 X10 Y0 I1 J0\nM2\n"),
    ("a division by zero", "G21 F600\nG1 X[1/0]\nM2\n"),
    ("an unknown word", "G21 F600\nG1 X1 Q\nM2\n"),
    ("two rapids to one point", "G21\nG0 X1\nG0 X1\nM2\n"),
    ("a subroutine", "G21 F600\no100 sub\nG1 X1\no100 endsub\no100 call\nM2\n"),
    ("inches", "G20 F10\nG1 X0.1\nM2\n"),
    ("incremental", "G21 F600\nG91\nG1 X1\nG1 X1\nM2\n"),
    ("an A word", "G21 F600\nG1 X1 A10\nM2\n"),
    ("a drilling cycle", "G21 F600\nG83 X0 Y0 Z-5 R1 Q1\nG80\nM2\n"),
    ("a dwell", "G21 F600\nG4 P0.5\nG1 X1\nM2\n"),
    ("parameters", "G21 F600\n#1=2\nG1 X#1\nM2\n"),
    ("moves after the end", "G21 F600\nG1 X1\nM30\nG1 X5\n"),
    ("a finite loop", "G21 F600\n#1=0\no1 while [#1 lt 3]\n#1=[#1+1]\nG1 X#1\n"
                      "o1 endwhile\nM2\n"),
    ("deep", "G21 F600\nG1 X-0.5 Y-0.5 Z-300\nM2\n"),
    ("no end", "G21 F600\nG1 X1\n"),
    ("a cubic spline", "G21 F600\nG5 I0 J3 P0 Q-3 X5 Y5\nM2\n"),
    ("a spline without P and Q", "G21 F600\nG5 I0 J3 X5 Y5\nM2\n"),
    ("a NURBS without its end", "G21 F600\nG5.2 X1 Y1 P1 L3\nX2 Y0 P1\nM2\n"),
    ("a NURBS of weight 0", "G21 F600\nG5.2 X1 Y1 P1\nX2 Y0 P0\nX3 Y1 P1\nG5.3\nM2\n"),
    ("a spline word by an expression", "G21 F600\n#1=2\nG5.1 I[#1] J[SIN[30]] X4 Y0\nM2\n"),
    ("a spline in the XZ plane", "G21 F600\nG18\nG5 I0 J1 P1 Q0 X1 Z1\nM2\n"),
]

#: CAM point files.
CSV_FILES: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("header only", "x,y,z\n"),
    ("a column missing", "x,y\n1,2\n"),
    ("one row", "x,y,z\n0,0,0\n"),
    ("two rows", "x,y,z\n0,0,0\n1,0,0\n"),
    ("a byte-order mark", "\ufeffx,y,z\n0,0,0\n1,0,0\n"),
    ("nan", "x,y,z\n0,0,0\nnan,0,0\n"),
    ("inf", "x,y,z\n0,0,0\n0,inf,0\n"),
    ("far beyond reach", "x,y,z\n0,0,0\n1e308,0,0\n"),
    ("not a number", "x,y,z\n0,0,0\nabc,0,0\n"),
    ("a cell missing", "x,y,z\n0,0,0\n1,,0\n"),
    ("a row short", "x,y,z\n0,0,0\n1,2\n"),
    ("a row long", "x,y,z\n0,0,0\n1,2,3,4\n"),
    ("extra columns", "x,y,z,colour\n0,0,0,red\n1,0,0,blue\n"),
    ("a zero tool axis", "x,y,z,i,j,k\n0,0,0,0,0,1\n1,0,0,0,0,0\n"),
    ("a huge tool axis", "x,y,z,i,j,k\n0,0,0,0,0,1\n1,0,0,1e308,1e308,1e308\n"),
    ("a nan tool axis", "x,y,z,i,j,k\n0,0,0,0,0,1\n1,0,0,nan,0,1\n"),
    ("the tool axis opposite the working one", "x,y,z,i,j,k\n0,0,0,0,0,-1\n1,0,0,0,0,-1\n"),
    ("a tool axis nearly opposite", "x,y,z,i,j,k\n0,0,0,1e-13,0,-1\n1,0,0,0,1e-13,-1\n"),
    ("a tilted tool axis", "x,y,z,i,j,k\n0,0,0,0.1,0,1\n1,0,0,0,0.1,1\n"),
    ("a partial tool axis", "x,y,z,i,j\n0,0,0,0,0\n"),
    ("feed 0", "x,y,z,feed\n0,0,0,600\n1,0,0,0\n"),
    ("a negative feed", "x,y,z,feed\n0,0,0,600\n1,0,0,-5\n"),
    ("a tiny feed", "x,y,z,feed\n0,0,0,1e-300\n1,0,0,1e-300\n"),
    ("a huge feed", "x,y,z,feed\n0,0,0,1e308\n1,0,0,1e308\n"),
    ("a nan feed", "x,y,z,feed\n0,0,0,nan\n1,0,0,nan\n"),
    ("repeated rows", "x,y,z\n0,0,0\n0,0,0\n0,0,0\n"),
    ("semicolons", "x;y;z\n0;0;0\n1;0;0\n"),
    ("quoted numbers", 'x,y,z\n"0","0","0"\n"1","0","0"\n'),
    ("spaces around numbers", "x,y,z\n 0 , 0 , 0 \n 1 , 0 , 0 \n"),
    ("upper-case header", "X,Y,Z\n0,0,0\n1,0,0\n"),
    ("Latin-1 bytes", b"x,y,z\n0,0,0\n1,0,0 \xe4\n"),
    ("binary", b"\x00\x01\x02\xff"),
]


#: Tool tables for ``pmwm nc --tool-table`` (with a program that asks for T1 and G43).
TOOL_TABLES: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("comments only", "; nothing\n;\n"),
    ("a good table", "T1 P1 D6 Z50 ; end mill\n"),
    ("no pocket", "T1 D6\n"),
    ("no tool", "P1 D6\n"),
    ("a tool twice", "T1 P1\nT1 P2\n"),
    ("a word twice", "T1 P1 Z1 Z2\n"),
    ("an unknown word", "T1 P1 K3\n"),
    ("a fractional tool", "T1.5 P1\n"),
    ("a negative tool", "T-1 P1\n"),
    ("a word without a number", "T1 P1 Z\n"),
    ("text for a number", "T1 P1 Zabc\n"),
    ("an exponent", "T1 P1 Z1e3\n"),
    ("a huge length", "T1 P1 Z1000000\n"),
    ("a negative diameter", "T1 P1 D-5\n"),
    ("lower case", "t1 p1 z5\n"),
    ("no spaces", "T1P1Z5D3\n"),
    ("tabs", "T1\tP1\tZ5\n"),
    ("CRLF", "T1 P1 Z5\r\nT2 P2 Z6\r\n"),
    ("a byte-order mark", "\ufeffT1 P1 Z5\n"),
    ("Latin-1 in a comment", b"T1 P1 Z5 ; Fr\xe4ser\n"),
    ("binary", b"\x00\x01\xff"),
    ("a comment without a semicolon", "T1 P1 Z5 (end mill)\n"),
    ("the other tool only", "T2 P2 Z5\n"),
    ("many tools", "".join(f"T{k} P{k} Z{k}\n" for k in range(1, 200))),
    ("a lathe tool", "T1 P1 X1 Z2 D0.4 I90 J45 Q2\n"),
    ("every offset", "T1 P1 X1 Y2 Z3 A4 B5 C6 U7 V8 W9 D10\n"),
    ("a pocket zero", "T1 P0 Z5\n"),
    ("a semicolon first", ";T1 P1 Z5\n"),
    ("a very long line", "T1 P1 Z5 ;" + "x" * 5000 + "\n"),
    ("only spaces", "   \n\t\n"),
]
TOOL_PROGRAM = "G21 F600\nT1 M6 G43\nG1 X1\nM2\n"


def _reference(rows, header="t,l1,l2,l3,theta4,theta5,theta6") -> str:
    return header + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)


_STILL = [(0.01 * k, 1.3, 1.3, 1.3, 0, 0.5, 0) for k in range(5)]  # case II, mid-stroke

#: Reference tables for ``pmwm simulate --reference FILE`` (case II, 0.02 s).
REFERENCE_TABLES: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("header only", "t,l1,l2,l3,theta4,theta5,theta6\n"),
    ("a good table", _reference(_STILL)),
    ("pmwm nc's columns", _reference([(*r, 0, 0, 0, 1) for r in _STILL],
                                     "t,l1,l2,l3,theta4,theta5,theta6,x,y,z,line")),
    ("a feed column", _reference([(*r, 1) for r in _STILL], "t,l1,l2,l3,theta4,theta5,theta6,"
                                 "feed")),
    ("a column missing", _reference([r[:6] for r in _STILL], "t,l1,l2,l3,theta4,theta5")),
    ("an unknown column", _reference([(*r, 3) for r in _STILL],
                                     "t,l1,l2,l3,theta4,theta5,theta6,speed")),
    ("a column twice", _reference([(*r, 1.3) for r in _STILL],
                                  "t,l1,l2,l3,theta4,theta5,theta6,l1")),
    ("columns in another order", _reference([(r[0], *r[1:][::-1]) for r in _STILL],
                                            "t,theta6,theta5,theta4,l3,l2,l1")),
    ("three rows", _reference(_STILL[:3])),
    ("too short for the run", _reference([(0.001 * k, *r[1:]) for k, r in enumerate(_STILL)])),
    ("not starting at 0", _reference([(r[0] + 1, *r[1:]) for r in _STILL])),
    ("time going back", _reference([_STILL[0], _STILL[2], _STILL[1], *_STILL[3:]])),
    ("a repeated time", _reference([_STILL[0], _STILL[1], _STILL[1], *_STILL[2:]])),
    ("a negative time", _reference([(-0.01, *_STILL[0][1:]), *_STILL])),
    ("a leg beyond its stroke", _reference([*_STILL[:2], (0.02, 5.0, 1.3, 1.3, 0, 0.5, 0),
                                            *_STILL[3:]])),
    ("a leg below its stroke", _reference([*_STILL[:2], (0.02, 0.1, 1.3, 1.3, 0, 0.5, 0),
                                           *_STILL[3:]])),
    ("a wrist beyond its range", _reference([*_STILL[:2], (0.02, 1.3, 1.3, 1.3, 0, 2.0, 0),
                                             *_STILL[3:]])),
    ("legs that do not assemble", _reference([(0.01 * k, 0.9, 1.7, 1.7, 0, 0.5, 0)
                                              for k in range(5)])),
    ("nan", _reference([*_STILL[:2], (0.02, "nan", 1.3, 1.3, 0, 0.5, 0), *_STILL[3:]])),
    ("inf", _reference([*_STILL[:2], (0.02, 1.3, "inf", 1.3, 0, 0.5, 0), *_STILL[3:]])),
    ("not a number", _reference([*_STILL[:2], (0.02, 1.3, 1.3, "abc", 0, 0.5, 0),
                                 *_STILL[3:]])),
    ("a cell missing", _reference([*_STILL[:2], (0.02, 1.3, 1.3, "", 0, 0.5, 0), *_STILL[3:]])),
    ("a row short", _reference(_STILL) + "0.05,1.3,1.3\n"),
    ("a row long", _reference(_STILL) + "0.05,1.3,1.3,1.3,0,0.5,0,9\n"),
    ("a huge time", _reference([*_STILL[:4], (1e308, *_STILL[4][1:])])),
    ("semicolons", _reference(_STILL).replace(",", ";")),
    ("upper-case header", _reference(_STILL).replace("theta", "THETA")),
    ("a byte-order mark", "\ufeff" + _reference(_STILL)),
    ("spaces in the header", _reference(_STILL).replace(",", ", ", 3)),
    ("Latin-1 bytes", _reference(_STILL).encode() + b"0.05,1.3,1.3,1.3,0,0.5,\xe4\n"),
    ("binary", b"\x00\x01\x02\xff"),
    ("a jump in one row", _reference([*_STILL[:2], (0.02, 1.35, 1.3, 1.3, 0, 0.5, 0),
                                      *_STILL[3:]])),
    ("a wrist turn past pi", _reference([(0.01 * k, 1.3, 1.3, 1.3, 3.1 + 0.02 * k, 0.5, 0)
                                         for k in range(5)])),
]


def run_cli(argv: list[str]) -> tuple[int | None, str, str]:
    """``pmwm argv`` in this process: (exit code, or None if it raised; stdout; stderr)."""
    from pmwm_pin.cli import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except BaseException as exc:  # noqa: BLE001 - anything escaping main is the finding
        return None, out.getvalue(), f"raised {type(exc).__name__}: {exc}"
    return code, out.getvalue(), err.getvalue()


def _temporaries() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("pmwm-nc-*")}


def snapshot(folder: Path) -> list[tuple[str, object]]:
    """Every entry below ``folder`` with its content (files), or its kind."""
    out = []
    for p in sorted(folder.rglob("*")):
        if p.is_symlink() or p.is_fifo():
            out.append((str(p), "special"))
        elif p.is_file():
            out.append((str(p), p.read_bytes()))
        else:
            out.append((str(p), "dir"))
    return out


def check_command(argv: list[str], folder: Path, output: Path | None, *,
                  codes: tuple[int, ...] = (0, 1, 2), owner: str | None = None) -> str | None:
    """Run a command line in ``folder``: the reason it breaks the rule, or None.

    ``output``: the output folder it names (on exit 2 it must not have been made or
    changed); ``owner``: the command whose manifest it must carry on success.
    """
    temps, before = _temporaries(), snapshot(folder)
    code, _, err = run_cli(argv)
    lines = err.strip().splitlines()
    if code not in codes:
        return f"exit {code}: {err.strip()[:300]}"
    if code == 2:
        if len(lines) != 1 or not lines[0].startswith("pmwm: error: "):
            return f"stderr {err!r}"
        if snapshot(folder) != before:
            return "wrote something while failing"
    elif owner and output is not None:
        manifest = json.loads((output / ".pmwm-manifest.json").read_text())
        if manifest.get("made_by") != f"pmwm {owner}":
            return f"its folder is not marked as {owner}'s"
    if _temporaries() - temps:
        return "left a temporary folder"
    return None


def write_input(path: Path, content: str | bytes) -> Path:
    """Write a case's content (text as UTF-8)."""
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def mutate_text(content: str | bytes, rng: random.Random, pool: list) -> bytes:
    """A random change of a program or CSV: lines of other cases spliced in, bytes changed."""
    data = content.encode() if isinstance(content, str) else content
    lines = data.split(b"\n")
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(["splice", "drop", "flip", "duplicate"])
        if kind == "splice":
            other = rng.choice(pool)[1]
            other = (other.encode() if isinstance(other, str) else other).split(b"\n")
            lines.insert(rng.randrange(len(lines) + 1), rng.choice(other))
        elif kind == "drop" and len(lines) > 1:
            lines.pop(rng.randrange(len(lines)))
        elif kind == "flip" and any(lines):
            k = rng.choice([i for i, ln in enumerate(lines) if ln])
            j = rng.randrange(len(lines[k]))
            lines[k] = lines[k][:j] + rng.choice([b"0", b"-", b".", b"9", b"(", b";", b"e",
                                                  b",", b"X", b"\xff"]) + lines[k][j + 1:]
        elif lines:
            k = rng.randrange(len(lines))
            lines.insert(k, lines[k])
    return b"\n".join(lines)


# ---------------------------------------------------------------------------- results
def _record(line: dict, **changes) -> dict:
    out = json.loads(json.dumps(line))
    for key, value in changes.items():
        target, _, sub = key.partition(".")
        if sub:
            if value is _DROP:
                out[target].pop(sub)
            else:
                out[target][sub] = value
        elif value is _DROP:
            out.pop(target)
        else:
            out[target] = value
    return out


def results_damages(header: str, ok: dict, failed: dict) -> list[tuple[str, bytes, bool]]:
    """Damaged results files from a good header line and records: (name, bytes, refused).

    ``refused``: the search must refuse the file, naming its line; otherwise it resumes.
    """
    def lines(*recs, raw: bytes = b"") -> bytes:
        return (header.encode() + b"\n" + b"".join(
            (r if isinstance(r, bytes) else json.dumps(r).encode()) + b"\n" for r in recs)
            + raw)

    bad = [
        ("margin is text", _record(ok, **{"objectives.margin": "a"})),
        ("margin is null", _record(ok, **{"objectives.margin": None})),
        ("margin is true", _record(ok, **{"objectives.margin": True})),
        ("an objective missing", _record(ok, **{"objectives.force": _DROP})),
        ("an objective too many", _record(ok, **{"objectives.cost": 1.0})),
        ("objectives is a list", _record(ok, objectives=[1, 2, 3, 4])),
        ("no objectives", _record(ok, objectives=_DROP)),
        ("status unknown", _record(ok, status="maybe")),
        ("id is a number", _record(ok, id=5)),
        ("id is not r<g>-<k>", _record(ok, id="x")),
        ("params is a list", _record(ok, params=[])),
        ("a parameter is text", _record(ok, **{"params.r_B": "a"})),
        ("a parameter is true", _record(ok, **{"params.r_B": True})),
        ("a failure's violation negative", _record(failed, violation=-1.0)),
        ("a failure without its violation", _record(failed, violation=_DROP)),
        ("a failure's violation is text", _record(failed, violation="far")),
        ("reason is a number", _record(failed, reason=5)),
        ("seconds is text", _record(ok, seconds="fast")),
        ("the record is a list", [1, 2]),
        ("the record is null", None),
    ]
    out = [(name, lines(rec), True) for name, rec in bad]
    nan = json.dumps(ok).replace(json.dumps(ok["objectives"]["force"]), "NaN", 1)
    inf = json.dumps(ok).replace(json.dumps(ok["objectives"]["force"]), "Infinity", 1)
    big = json.dumps(ok).replace(json.dumps(ok["objectives"]["force"]), "1e400", 1)
    out += [
        ("an objective NaN", lines(nan.encode()), True),
        ("an objective Infinity", lines(inf.encode()), True),
        ("an objective 1e400", lines(big.encode()), True),
        ("a line of garbage", lines(b"garbage"), True),
        ("a blank line", lines(b"", ok), True),
        ("the header twice", lines(header.encode(), ok), True),
        ("Latin-1 bytes", lines(b'{"id": "r0-00000", "x": "\xe4"}'), True),
        ("a foreign header", b'{"search": "another"}\n', True),
        ("a header of garbage", b"garbage\n", True),
        ("empty", b"", False),
        ("only the header", lines(), False),
        ("the header cut", header.encode()[:10], False),
        ("the last line cut", lines(ok, raw=json.dumps(failed).encode()[:20]), False),
        ("a byte-order mark", b"\xef\xbb\xbf" + lines(ok), False),
    ]
    return out


# ---------------------------------------------------------------------------- study configs
#: Study configurations (TOML unless the name ends in '.yaml'), every one to be refused.
STUDY_CONFIGS: list[tuple[str, str]] = [
    ("a name that climbs out", 'cases = []\n[designs."x/../../../thesis"]\ncase = "II"\n'),
    ("an absolute name", 'cases = []\n[designs."/tmp/evil"]\ncase = "II"\n'),
    ("an empty name", 'cases = []\n[designs.""]\ncase = "II"\n'),
    ("the name '..'", 'cases = []\n[designs.".."]\ncase = "II"\n'),
    ("the name '.'", 'cases = []\n[designs."."]\ncase = "II"\n'),
    ("a backslash", 'cases = []\n[designs."a\\\\b"]\ncase = "II"\n'),
    ("a hidden name", 'cases = []\n[designs.".x"]\ncase = "II"\n'),
    ("a space", 'cases = []\n[designs."my design"]\ncase = "II"\n'),
    ("a NUL", 'cases = []\n[designs."a\\u0000b"]\ncase = "II"\n'),
    ("a name of 65 characters", f'cases = []\n[designs.{"x" * 65}]\ncase = "II"\n'),
    ("a case's name for another case", '[designs.II]\ncase = "III"\n'),
    ("a case's name in lower case", 'cases = []\n[designs.ii]\ncase = "II"\n'),
    ("two names that differ in case", 'cases = []\n[designs.a]\ncase = "II"\n'
                                      '[designs.A]\ncase = "III"\n'),
    ("a case in lower case", 'cases = ["ii"]\n'),
    ("an unknown case", 'cases = ["IV"]\n'),
    ("cases as a string", 'cases = "II"\n'),
    ("a case that is a number", 'cases = [1]\n'),
    ("a case twice", 'cases = ["II", "II"]\n'),
    ("nothing to study", 'cases = []\n'),
    ("designs is a number", 'designs = 5\n'),
    ("a design that is a number", 'cases = []\n[designs]\nx = 5\n'),
    ("a design of an unknown case", 'cases = []\n[designs.x]\ncase = "IV"\n'),
    ("a parameter that is text", 'cases = []\n[designs.x]\ncase = "II"\nr_B = "abc"\n'),
    ("a negative parameter", 'cases = []\n[designs.x]\ncase = "II"\nr_B = -1\n'),
    ("an unknown parameter", 'cases = []\n[designs.x]\ncase = "II"\ncolour = 1\n'),
    ("force is text", 'force = "x"\n'),
    ("force is nan", 'force = nan\n'),
    ("one sample", 'samples = 1\n'),
    ("an empty output", 'output = ""\n'),
    ("the working folder as output", 'output = "."\n'),
    ("an unknown key", 'colour = "red"\n'),
    ("turns inf", 'turns = inf\n'),
    ("resolution 0", 'resolution = 0\n'),
    ("a sweep too fine", 'sweep_spacing = 1e-9\n'),
    ("not TOML", 'cases = [\n'),
    ("a key that is not text.yaml", '1: 2\n'),
]


def config_path(folder: Path, name: str, text: str) -> Path:
    """The file of a study-configuration case."""
    return write_input(folder / ("study.yaml" if name.endswith(".yaml") else "study.toml"),
                       text)


def remove_quietly(path: Path) -> None:
    """Remove a file or folder a case made (tests and the fuzz clean up between cases)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


_LOG_HEADER = "t,l1,l2,l3,theta4,theta5,theta6,f1,f2,f3,tau4,tau5,tau6"


def _log(n=600, *, rate=500.0, header=_LOG_HEADER, edit=None) -> str:
    """A log of case II held at mid-stroke (``n`` samples), a row changed by ``edit``."""
    rows = [[k / rate, 1.3, 1.3, 1.3, 0.0, 0.5, 0.0, 997.0, -784.0, -784.0, 0.0, 0.1, 0.0]
            for k in range(n)]
    text = [",".join(f"{x:.9g}" for x in r) for r in rows]
    if edit:
        text = edit(text)
    return header + "\n" + "\n".join(text) + "\n"


def _row(k, cell, value):
    def edit(rows):
        cells = rows[k].split(",")
        cells[cell] = value
        return rows[:k] + [",".join(cells)] + rows[k + 1:]
    return edit


#: Logs for ``pmwm identify fit DATA.csv`` (case II).
LOGS: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("header only", _LOG_HEADER + "\n"),
    ("a column missing", _log(header=_LOG_HEADER.replace(",tau6", ""),
                              edit=lambda r: [x.rsplit(",", 1)[0] for x in r])),
    ("an unknown column", _log(header=_LOG_HEADER + ",temp", edit=lambda r: [x + ",1" for x in r])),
    ("a column twice", _log(header=_LOG_HEADER + ",f1", edit=lambda r: [x + ",1" for x in r])),
    ("three rows", _log(3)),
    ("too few samples", _log(60)),
    ("a rate too low", _log(400, rate=20.0)),
    ("uneven times", _log(edit=_row(100, 0, "0.2005"))),
    ("time going back", _log(edit=_row(100, 0, "0.1"))),
    ("a repeated time", _log(edit=_row(101, 0, "0.2"))),
    ("nan", _log(edit=_row(5, 3, "nan"))),
    ("inf", _log(edit=_row(5, 8, "inf"))),
    ("not a number", _log(edit=_row(5, 2, "abc"))),
    ("a cell missing", _log(edit=_row(5, 4, ""))),
    ("a row short", _log() + "1.2,1.3\n"),
    ("a row long", _log() + ",".join(["1.2"] * 14) + "\n"),
    ("a leg beyond its stroke", _log(edit=_row(7, 1, "9.0"))),
    ("a leg below its stroke", _log(edit=_row(7, 2, "0.1"))),
    ("a wrist beyond its range", _log(edit=_row(7, 5, "2.0"))),
    ("legs that do not assemble", _log(edit=lambda r: [x.replace("1.3,1.3,1.3",
                                                                 "0.9,1.7,1.7", 1) for x in r])),
    ("a huge effort", _log(edit=_row(9, 7, "1e308"))),
    ("semicolons", _log().replace(",", ";")),
    ("upper-case header", _log().replace("theta", "THETA")),
    ("a byte-order mark", "\ufeff" + _log()),
    ("spaces in the header", _log().replace(",", ", ", 4)),
    ("Latin-1 bytes", _log().encode() + b"0.5,1.3,\xe4\n"),
    ("binary", b"\x00\x01\x02\xff"),
    ("CRLF", _log().replace("\n", "\r\n")),
    ("a negative start", _log(edit=lambda r: [f"{float(x.split(',')[0]) - 5:.9g},"
                                              + x.split(",", 1)[1] for x in r])),
    ("huge times", _log(edit=lambda r: [f"{1e300 + k:.9g}," + x.split(",", 1)[1]
                                        for k, x in enumerate(r)])),
]


_MEASURED_HEADER = "l1,l2,l3,theta4,theta5,theta6,x,y,z"
#: twelve planned poses of case II and the TCP of a machine built a few tenths of a mm off
_MEASURED_ROWS = [
    "1.64211131,1.37220934,1.69301773,-1.34572241,-0.0326664554,1.14763277,-0.302526637,"
    "0.783617473,1.92757046",
    "1.64229701,1.64445393,1.30671689,-1.19940143,-0.329832058,0.811846435,-0.481700634,"
    "-0.725317425,1.85951368",
    "1.37598112,1.61712406,1.68647561,1.09427726,-1.07184505,0.85074943,0.626880892,"
    "-0.0297320826,1.87263941",
    "1.59808657,1.2601352,1.54964476,0.890523441,0.870358952,0.552719872,-0.379178915,"
    "0.782320848,1.71493423",
    "0.930294872,0.957303892,1.03558631,-2.98686456,-0.449690883,-2.26768213,0.24144136,"
    "0.153014621,1.44411036",
    "0.963604414,1.03537347,0.921295031,0.161720466,0.013480885,-0.248662149,0.035741896,"
    "-0.204750186,1.47745123",
    "1.68070855,1.60899798,1.58707124,2.55434664,1.26707884,2.50375827,-0.418977124,"
    "0.0801744331,1.95003786",
    "1.37504855,1.6027361,1.44252788,2.93673077,-1.14785242,-1.57236197,0.589140358,"
    "-0.392318186,1.73166795",
    "1.32292015,1.2802254,1.03639672,0.373680647,0.00490517175,1.20904371,-0.385362971,"
    "-0.490523785,1.62535701",
    "1.45960128,1.35464361,1.59591615,2.24016178,-1.54083387,-1.60941743,0.198435414,"
    "0.306565434,1.73803221",
    "1.32933023,1.01107383,1.34248975,-1.95645488,0.444292587,1.93498138,-0.389314043,"
    "0.564487394,1.59501576",
    "0.913340886,1.21170912,1.20252285,2.81431515,1.20715777,-1.55884521,0.374963248,"
    "0.056052692,1.44394878",
]


def _measured(*, header=_MEASURED_HEADER, edit=None, rows=None) -> str:
    """The twelve measured poses (or ``rows``), changed by ``edit``."""
    text = list(_MEASURED_ROWS if rows is None else rows)
    if edit:
        text = edit(text)
    return header + "\n" + "\n".join(text) + "\n"


def _columns(k_from: int, scale: float = 1.0, shift: float = 0.0):
    """Every row's cells from ``k_from`` on times ``scale`` plus ``shift``."""
    def edit(rows):
        out = []
        for row in rows:
            cells = row.split(",")
            cells[k_from:] = [f"{float(c) * scale + shift:.9g}" for c in cells[k_from:]]
            out.append(",".join(cells))
        return out
    return edit


#: Measurements for ``pmwm calibrate fit MEASURED.csv`` (case II).
MEASUREMENTS: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("header only", _MEASURED_HEADER + "\n"),
    ("a column missing", _measured(header=_MEASURED_HEADER.replace(",z", ""),
                                   edit=lambda r: [x.rsplit(",", 1)[0] for x in r])),
    ("an unknown column", _measured(header=_MEASURED_HEADER + ",w",
                                    edit=lambda r: [x + ",1" for x in r])),
    ("a column twice", _measured(header=_MEASURED_HEADER + ",x",
                                 edit=lambda r: [x + ",1" for x in r])),
    ("nan", _measured(edit=_row(3, 7, "nan"))),
    ("inf", _measured(edit=_row(3, 2, "inf"))),
    ("not a number", _measured(edit=_row(4, 1, "abc"))),
    ("a cell missing", _measured(edit=_row(4, 5, ""))),
    ("a row short", _measured() + "1.2,1.3\n"),
    ("a row long", _measured() + ",".join(["1.2"] * 10) + "\n"),
    ("a leg beyond its stroke", _measured(edit=_row(2, 0, "1.9"))),
    ("a leg below its stroke", _measured(edit=_row(2, 1, "0.5"))),
    ("a wrist pitch beyond its range", _measured(edit=_row(5, 4, "1.7"))),
    ("angles in degrees", _measured(edit=_row(6, 3, "146.4"))),
    ("legs that do not assemble", _measured(edit=lambda r: [
        "0.9,1.7,1.7" + x[x.index(",", x.index(",", x.index(",") + 1) + 1):] for x in r])),
    ("a passive joint out of range", _measured(edit=lambda r: r[:1] + [
        "1.30945730,1.66037096,1.01532769,0,0.5,0,0.3,0.1,1.5"] + r[2:])),
    ("positions in mm", _measured(edit=_columns(6, 1000.0))),
    ("positions in another frame", _measured(edit=_columns(6, shift=0.3))),
    ("one position far off", _measured(edit=_row(8, 6, "0.5"))),
    ("a huge position", _measured(edit=_row(8, 8, "1e308"))),
    ("too few poses", _measured(rows=_MEASURED_ROWS[:5])),
    ("one pose twelve times", _measured(rows=[_MEASURED_ROWS[0]] * 12)),
    ("semicolons", _measured().replace(",", ";")),
    ("upper-case header", _measured().replace("theta", "THETA")),
    ("a byte-order mark", "\ufeff" + _measured()),
    ("spaces in the header", _measured().replace(",", ", ", 4)),
    ("Latin-1 bytes", _measured().encode() + b"1.3,1.3,\xe4\n"),
    ("binary", b"\x00\x01\x02\xff"),
    ("CRLF", _measured().replace("\n", "\r\n")),
    ("the good file", _measured()),
]


def _calibration(edit=None, design: str = "II") -> str:
    """A calibration.json of case II a few tenths of a millimetre off, changed by ``edit``."""
    from pmwm_pin.design.calibration import FRAMES, NAMES, UNITS, drawing
    from pmwm_pin.design.parameters import Design

    nominal = drawing(Design.case(design))
    table = {"design": design, "parameters": [
        {"name": n, "unit": u, "frame": f, "drawing": float(nominal[k]),
         "value": float(nominal[k]) + 1e-4 * (k % 5 - 2), "deviation": 1e-4 * (k % 5 - 2),
         "std": 1e-5, "identified": True}
        for k, (n, u, f) in enumerate(zip(NAMES, UNITS, FRAMES, strict=True))]}
    if edit:
        edit(table)
    return json.dumps(table, indent=1)


def _set(k, key, value):
    def edit(table):
        table["parameters"][k][key] = value
    return edit


#: calibration.json files for ``--calibration`` (``pmwm ik``, ``nc``, ``urdf``; case II).
CALIBRATIONS: list[tuple[str, str | bytes]] = [
    ("empty", ""),
    ("not JSON", "deviation = 1"),
    ("an empty object", "{}"),
    ("a list", "[1, 2]"),
    ("a number", "3"),
    ("parameters an object", json.dumps({"design": "II", "parameters": {"d4": 1}})),
    ("parameters a list of numbers", json.dumps({"design": "II", "parameters": [1, 2]})),
    ("a row without a deviation", _calibration(lambda t: t["parameters"][4].pop("deviation"))),
    ("a row without a drawing", _calibration(lambda t: t["parameters"][4].pop("drawing"))),
    ("a row without a name", _calibration(lambda t: t["parameters"][2].pop("name"))),
    ("a deviation as text", _calibration(_set(3, "deviation", "0.0001"))),
    ("a deviation null", _calibration(_set(3, "deviation", None))),
    ("a deviation true", _calibration(_set(3, "deviation", True))),
    ("a deviation false", _calibration(_set(3, "deviation", False))),
    ("a deviation NaN", _calibration(_set(3, "deviation", float("nan")))),
    ("a deviation infinite", _calibration(_set(3, "deviation", float("inf")))),
    ("a deviation of 30 cm", _calibration(_set(3, "deviation", 0.3))),
    ("a zero of 2 rad", _calibration(_set(25, "deviation", 2.0))),
    ("a deviation a list", _calibration(_set(3, "deviation", [0.0]))),
    ("a parameter missing", _calibration(lambda t: t["parameters"].pop(10))),
    ("a parameter twice", _calibration(lambda t: t["parameters"].append(
        dict(t["parameters"][0])))),
    ("an unknown parameter", _calibration(lambda t: t["parameters"].append(
        dict(t["parameters"][0], name="leg4_base_x")))),
    ("a name a list", _calibration(_set(0, "name", ["leg1_base_x"]))),
    ("another design", _calibration(design="III")),
    ("case III's relabelled II", _calibration(lambda t: t.update(design="II"),
                                              design="III")),  # the same centres: taken
    ("no design", _calibration(lambda t: t.pop("design"))),
    ("other drawing values", _calibration(_set(0, "drawing", 0.55))),
    ("deep nesting", "[" * 100_000 + "]" * 100_000),
    ("trailing garbage", _calibration() + "}"),
    ("a byte-order mark", "\ufeff" + _calibration()),
    ("Latin-1 bytes", _calibration().encode().replace(b'"II"', b'"\xe4"')),
    ("binary", b"\x00\x01\x02\xff"),
    ("the good file", _calibration()),
]
