"""RS274NGC programs through LinuxCNC's own interpreter, ``rs274``, into canonical calls.

``rs274`` (Debian's ``linuxcnc-uspace``) reads a program as LinuxCNC runs it (units, modes,
arcs in any plane, parameters and expressions, O-word subroutines, canned cycles) and prints
one canonical machining call a line: ``STRAIGHT_TRAVERSE``, ``STRAIGHT_FEED``, ``ARC_FEED``,
``SET_FEED_RATE``, ``USE_LENGTH_UNITS``, ``SELECT_PLANE``, ``COMMENT`` …. It does not print
the source line, so every line of a copy of the program gets a last comment
``(pmwm-line N)``; rs274 reports a block's comment before its motions, which ties every call
to its line (in a subroutine, to the subroutine's line).

Where rs274 is looked for: ``$PMWM_RS274``; ``rs274`` on PATH (``apt-get install
linuxcnc-uspace``); ``/opt/pmwm-linuxcnc/usr/bin/rs274`` (``tools/install_rs274.sh``: the
package unpacked, without the rest of LinuxCNC).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import InvalidInput, PmwmError

UNPACKED = Path("/opt/pmwm-linuxcnc")  #: where tools/install_rs274.sh unpacks linuxcnc-uspace
HOW_TO_GET = ("LinuxCNC's rs274 interpreter is not installed: run tools/install_rs274.sh as "
              "root (or apt-get install linuxcnc-uspace), or set PMWM_RS274")
_MARK = "pmwm-line"
_CALL = re.compile(r"^\s*\d+\s+N(\S+)\s+([A-Z_0-9]+)\((.*)\)\s*$")


class InterpreterMissing(PmwmError):
    """rs274 cannot be found (the message says how to get it)."""

    def __init__(self):
        super().__init__(HOW_TO_GET)


@dataclass(frozen=True)
class Call:
    """One canonical call: its name, its arguments as text, the program line and N word."""

    name: str
    args: tuple[str, ...]
    line: int
    n: str | None


def find_rs274() -> tuple[str, dict[str, str]]:
    """The rs274 executable and the environment it needs.

    Raises:
        InterpreterMissing: nowhere to be found.
    """
    env = dict(os.environ)
    given = os.environ.get("PMWM_RS274")
    if given:
        if not os.access(given, os.X_OK):
            raise InterpreterMissing()
        return given, env
    on_path = shutil.which("rs274")
    if on_path:
        return on_path, env
    unpacked = UNPACKED / "usr" / "bin" / "rs274"
    if unpacked.is_file():
        lib = str(UNPACKED / "usr" / "lib")
        env["LD_LIBRARY_PATH"] = lib + os.pathsep + env.get("LD_LIBRARY_PATH", "")
        return str(unpacked), env
    raise InterpreterMissing()


def marked(text: str) -> str:
    """The program with ``(pmwm-line N)`` as the last comment of every non-empty line."""
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        body, semi, rest = line.partition(";")
        stripped = body.strip()
        if not stripped or stripped.startswith("%"):
            out.append(line)
            continue
        out.append(f"{body.rstrip()} ({_MARK} {number})" + (f" ;{rest}" if semi else ""))
    return "\n".join(out) + "\n"


def canonical(program: str | os.PathLike, *, timeout: float = 120.0) -> list[Call]:
    """The canonical calls of an RS274NGC program, each with its source line.

    Raises:
        InvalidInput: the program cannot be read, or rs274 reports an error (its message and
            the line are named), or does not finish within ``timeout`` seconds.
        InterpreterMissing: rs274 is not installed.
    """
    path = Path(program)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput("program", f"cannot read {path}: {exc}") from None
    exe, env = find_rs274()
    with tempfile.TemporaryDirectory(prefix="pmwm-nc-") as tmp:
        work = Path(tmp)
        (work / "tool.tbl").write_text("T1 P1 D0.5 Z0\n")
        (work / "program.ngc").write_text(marked(text))
        error = _run(exe, env, work, timeout)
        if error:
            raise InvalidInput(str(path), error)
        calls_text = (work / "calls.txt").read_text() if (work / "calls.txt").exists() else ""
    return parse_calls(calls_text)


def _run(exe: str, env: dict, work: Path, timeout: float) -> str | None:
    """Run rs274 in ``work``; its first error (with the line it names), or None.

    rs274 reports an error on stderr and goes on, and a program without an end makes it
    repeat that error forever: it is stopped at the first error (or at ``timeout``).
    """
    import threading

    proc = subprocess.Popen([exe, "-t", "tool.tbl", "-n", "0", "-g", "program.ngc",
                             "calls.txt"], cwd=work, env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    lines: list[str] = []
    try:
        for raw in proc.stderr:
            text = raw.strip()
            if text and text != "executing":
                lines.append(text)
            if len(lines) >= 2:  # the message and the block it names
                proc.kill()
                break
    finally:
        timer.cancel()
        proc.stderr.close()
        returncode = proc.wait()
    if lines:
        return _error(lines)
    if returncode != 0:
        return f"the interpreter stopped (exit {returncode}; timeout {timeout:g} s)"
    return None


def _error(lines: list[str]) -> str:
    """rs274's message with the program line it names."""
    found = next((re.search(rf"\({_MARK} (\d+)\)", ln) for ln in lines[1:]
                  if _MARK in ln), None)
    return (f"line {found.group(1)}: " if found else "") + lines[0]


def parse_calls(text: str) -> list[Call]:
    """Canonical calls from rs274's output, tagged with the line of the last mark comment."""
    calls, line = [], 0
    for raw in text.splitlines():
        m = _CALL.match(raw)
        if not m:
            continue
        n_word, name, args = m.groups()
        if name == "COMMENT":
            mark = re.fullmatch(rf'"{_MARK} (\d+)"', args.strip())
            if mark:
                line = int(mark.group(1))
                continue
        parts = tuple(a.strip() for a in args.split(",")) if args.strip() else ()
        calls.append(Call(name, parts, line, None if set(n_word) == {"."} else n_word))
    return calls
