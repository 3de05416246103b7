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
from ..files import read_input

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


#: The bounds of one interpretation: a program that would pass any is stopped, and named.
TIMEOUT = 120.0  #: seconds of rs274
MAX_OUTPUT = 200 * 2**20  #: bytes of canonical calls (read from a pipe: nothing on disk)
MAX_MOTIONS = 1_000_000  #: motion calls (each gives the path a point at least)
_MOTIONS = (b"STRAIGHT_TRAVERSE(", b"STRAIGHT_FEED(", b"ARC_FEED(", b"STRAIGHT_PROBE(",
            b"RIGID_TAP(", b"NURBS_FEED(")


def read_program(path: Path, what: str = "program") -> str:
    """The text of a program or points file (:func:`pmwm_pin.files.read_input`).

    UTF-8 (a byte-order mark dropped) or, failing that, Latin-1 (older CAM posts' comments).

    Raises:
        InvalidInput: not a regular file, too large, or unreadable.
    """
    data = read_input(path, what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # G-code itself is ASCII


def canonical(program: str | os.PathLike, *, timeout: float | None = None) -> list[Call]:
    """The canonical calls of an RS274NGC program, each with its source line.

    rs274 runs in its own session (a Ctrl-C reaches pmwm only, which then stops it), dies
    with pmwm, and writes into a pipe: a program that does not end is stopped after
    ``timeout`` seconds (default :data:`TIMEOUT`), :data:`MAX_OUTPUT` bytes or
    :data:`MAX_MOTIONS` motions, whichever comes first, and nothing is left in the
    temporary folder.

    Raises:
        InvalidInput: the program cannot be read or is not a regular file, rs274 reports an
            error (its message and the line are named), or a bound is passed (named).
        InterpreterMissing: rs274 is not installed.
    """
    path = Path(program)
    text = read_program(path)
    exe, env = find_rs274()
    timeout = TIMEOUT if timeout is None else timeout
    with tempfile.TemporaryDirectory(prefix="pmwm-nc-") as tmp:
        work = Path(tmp)
        (work / "tool.tbl").write_text("T1 P1 D0.5 Z0\n")
        (work / "program.ngc").write_text(marked(text))
        error, output = _run(exe, env, work, timeout)
    if error:
        raise InvalidInput(str(path), error)
    return parse_calls(output)


class _Output:
    """What rs274 has written so far, and the first bound it passed (None: none yet)."""

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = self.motions = 0
        self.errors = b""
        self.bound: str | None = None

    def calls(self, data: bytes) -> None:
        self.chunks.append(data)
        self.size += len(data)
        self.motions += sum(data.count(m) for m in _MOTIONS)
        if self.size > MAX_OUTPUT:
            self.bound = (f"the program makes more than {MAX_OUTPUT // 2**20} MB of canonical "
                          "calls (an endless loop?)")
        elif self.motions > MAX_MOTIONS:
            self.bound = (f"the program makes more than {MAX_MOTIONS:,} motions, the most a "
                          "path may have (an endless loop?)")

    def error(self, data: bytes) -> None:
        self.errors += data
        if len(_messages(self.errors)) >= 2:  # the message and the block it names
            self.bound = ""


def _run(exe: str, env: dict, work: Path, timeout: float) -> tuple[str | None, str]:
    """Run rs274 in ``work``: (its first error with the line it names, or None; the calls).

    rs274 reports an error on stderr and goes on, and a program without an end makes it
    repeat that error forever: it is stopped at the first error, or at a bound.
    """
    import selectors
    import time

    from ..processes import die_with_parent

    proc = subprocess.Popen([exe, "-t", "tool.tbl", "-n", "0", "-g", "program.ngc"],
                            cwd=work, env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=die_with_parent)
    out = _Output()
    deadline = time.monotonic() + timeout
    try:
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ, out.calls)
            sel.register(proc.stderr, selectors.EVENT_READ, out.error)
            while sel.get_map() and out.bound is None:
                left = deadline - time.monotonic()
                if left <= 0:
                    out.bound = f"the interpreter ran past {timeout:g} s (an endless loop?)"
                    break
                for key, _ in sel.select(min(left, 1.0)):
                    _take(sel, key)
    finally:  # on a bound, an error, Ctrl-C or SIGTERM alike: rs274 ends now
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    lines = _messages(out.errors)
    if lines:
        return _error(lines), ""
    if out.bound:
        return out.bound, ""
    if proc.returncode != 0:
        return f"the interpreter stopped (exit {proc.returncode})", ""
    return None, b"".join(out.chunks).decode("latin-1")


def _take(sel, key) -> None:
    """Read what a pipe of rs274 holds into its handler; unregister it at its end."""
    data = os.read(key.fd, 1 << 20)
    if data:
        key.data(data)
    else:
        sel.unregister(key.fileobj)


def _messages(errors: bytes) -> list[str]:
    """rs274's stderr lines that say something (not its ``executing``)."""
    text = errors.decode("latin-1")
    return [ln.strip() for ln in text.splitlines() if ln.strip() and ln.strip() != "executing"]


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
