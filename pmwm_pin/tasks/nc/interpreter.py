"""RS274NGC programs through LinuxCNC's own interpreter, ``rs274``, into canonical calls.

``rs274`` (Debian's ``linuxcnc-uspace``) reads a program as LinuxCNC runs it (units, modes,
arcs in any plane, parameters and expressions, O-word subroutines, canned cycles) and prints
one canonical machining call a line: ``STRAIGHT_TRAVERSE``, ``STRAIGHT_FEED``, ``ARC_FEED``,
``SET_FEED_RATE``, ``USE_LENGTH_UNITS``, ``SELECT_PLANE``, ``COMMENT`` …. It does not print
the source line, so it runs a marked copy of the program (:mod:`.marking`: a comment line
``(pmwm-line N)`` before each line N, which rs274 reports as it executes it, so every call
is tied to its line). Its messages go into the same stream, line-buffered (``stdbuf -oL``),
so an error comes after the mark of the line that made it.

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

from pmwm_pin.exceptions import InvalidInput, PmwmError
from pmwm_pin.support.files import read_input
from pmwm_pin.tasks.nc.canon import MOTIONS, SPLINES
from pmwm_pin.tasks.nc.marking import MARK, marked

UNPACKED = Path("/opt/pmwm-linuxcnc")  #: where tools/install_rs274.sh unpacks linuxcnc-uspace
HOW_TO_GET = ("LinuxCNC's rs274 interpreter is not installed: run tools/install_rs274.sh as "
              "root (or apt-get install linuxcnc-uspace), or set PMWM_RS274")
_CALL = re.compile(r"^\s*\d+\s+N(\S+)\s+([A-Za-z_0-9.]+)\((.*)\)\s*$")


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


#: The bounds of one interpretation: a program that would pass any is stopped, and named.
TIMEOUT = 120.0  #: seconds of rs274
MAX_OUTPUT = 200 * 2**20  #: bytes of canonical calls (read from a pipe: nothing on disk)
MAX_MOTIONS = 1_000_000  #: motion calls (each gives the path a point at least)
#: the calls that move the tool, the ones refused included (each is a point at least)
_MOTIONS = MOTIONS | SPLINES | {"STRAIGHT_PROBE", "RIGID_TAP", "NURBS_G5_FEED"}


DEFAULT_TOOLS = "T1 P1 D10 Z0 ; pmwm's default: tool 1, 10 mm across, no length\n"
#: the tool-table words that are lengths (in mm in pmwm's tables; rs274 reads inches)
_LENGTH_WORDS = frozenset("XYZUVWD")


def canonical(program: str | os.PathLike, *, timeout: float | None = None,
              tool_table: str | os.PathLike | None = None,
              subroutine_path: list[str | os.PathLike] | None = None) -> list[Call]:
    """The canonical calls of an RS274NGC program, each with its source line.

    ``tool_table``: a LinuxCNC tool table in mm (checked and read by :func:`inch_table`;
    default :data:`DEFAULT_TOOLS`). ``subroutine_path``: the folders where ``o<name> call`` looks
    for ``name.ngc`` (LinuxCNC's ``[RS274NGC]SUBROUTINE_PATH``; default the program's own).

    rs274 runs in its own session (a Ctrl-C reaches pmwm only, which then stops it), dies
    with pmwm, and writes into a pipe: a program that does not end is stopped after
    ``timeout`` seconds (default :data:`TIMEOUT`), :data:`MAX_OUTPUT` bytes or
    :data:`MAX_MOTIONS` motions, whichever comes first, and nothing is left in the
    temporary folder.

    Raises:
        InvalidInput: the program or table cannot be read or is not a regular file, the
            table is malformed (its line named), rs274 reports an error (its message and
            the line are named), or a bound is passed (named).
        InterpreterMissing: rs274 is not installed.
    """
    path = Path(program)
    data = read_input(path, "program")
    tools = DEFAULT_TOOLS
    if tool_table is not None:
        tools = read_input(tool_table, "--tool-table").decode("latin-1")
    tools = inch_table(tools, str(tool_table or "the default tool table"))
    folders = _folders(subroutine_path or [path.parent])
    exe, env = find_rs274()
    with tempfile.TemporaryDirectory(prefix="pmwm-nc-") as tmp:
        work = Path(tmp)
        (work / "tool.tbl").write_text(tools)
        (work / "pmwm.ini").write_text("[RS274NGC]\nSUBROUTINE_PATH = " + ":".join(
            str(f.resolve()) for f in folders) + "\n")
        copy, origin = marked(data)
        (work / "program.ngc").write_bytes(copy)
        error, output = _run(exe, env, work, TIMEOUT if timeout is None else timeout)
    if error:
        raise InvalidInput(str(path), _users_lines(error, path.name, origin))
    return parse_calls(output)


def _folders(given: list) -> list[Path]:
    """The subroutine folders, each an existing folder."""
    folders = [Path(f) for f in given]
    for folder in folders:
        if not folder.is_dir():
            raise InvalidInput("--subroutine-path", f"{folder} is not a folder")
    return folders


def _users_lines(error: str, name: str, origin: list[int]) -> str:
    """rs274's message about its copy of the program, about the user's file and lines."""
    def line(m: re.Match) -> str:
        k = int(m.group(2))
        return m.group(1) + str(origin[k - 1] if 0 < k <= len(origin) else k)

    return re.sub(r"(from line: )(\d+)", line, error.replace("program.ngc", name))


_TOOL_WORDS = re.compile(r"([TPXYZABCUVWDIJQ])\s*([-+]?(?:\d+\.?\d*|\.\d+))", re.IGNORECASE)


def inch_table(text: str, where: str) -> str:
    """A LinuxCNC tool table in mm, checked, as the standalone rs274 reads it (in inches).

    Each line ``T<n> P<n>`` and the optional offsets ``X Y Z A B C U V W`` (mm, degrees),
    diameter ``D`` (mm), angles ``I J`` (degrees), orientation ``Q``, then a ``;``
    comment. rs274 without LinuxCNC's configuration takes the table's lengths in inches
    (a machine in inches), so they are divided by 25.4 here; it gives the program the same
    lengths in its own units.

    Raises:
        InvalidInput: naming the line and what is wrong with it.
    """
    seen: set[int] = set()
    out = []
    for number, raw in enumerate(text.splitlines(), start=1):
        body = raw.split(";", 1)[0].strip()
        if not body:
            continue
        values = _tool_line(body, f"{where}: line {number}")
        if int(values["T"]) in seen:
            raise InvalidInput("--tool-table", f"{where}: line {number}: tool "
                               f"T{int(values['T'])} is given twice")
        seen.add(int(values["T"]))
        out.append(" ".join(f"{k}{v / 25.4 if k in _LENGTH_WORDS else v:.12g}"
                            for k, v in values.items()))
    return "\n".join(out) + "\n"


def _tool_line(body: str, where: str) -> dict[str, float]:
    """The words of a tool-table line (its comment cut off) by letter, checked."""
    words = _TOOL_WORDS.findall(body)
    rest = _TOOL_WORDS.sub("", body).strip()
    letters = [w[0].upper() for w in words]
    if rest:
        raise InvalidInput("--tool-table", f"{where}: {rest!r} is not a tool-table word "
                           "(T P X Y Z A B C U V W D I J Q)")
    if len(set(letters)) != len(letters) or "T" not in letters or "P" not in letters:
        raise InvalidInput("--tool-table", f"{where}: each of T (tool) and P (pocket) once, "
                           "and no word twice")
    values = dict(zip(letters, (float(w[1]) for w in words), strict=True))
    if values["T"] != int(values["T"]) or values["T"] < 0 or values["P"] < 0:
        raise InvalidInput("--tool-table", f"{where}: T and P are whole numbers >= 0")
    return values


class _Output:
    """rs274's merged output so far.

    The calls, its first error with the line of the mark before it, and the first bound
    passed (None: none yet).
    """

    def __init__(self):
        self.chunks: list[bytes] = []
        self.partial = b""
        self.size = self.motions = 0
        self.line = 0  # of the last mark seen
        self.errors: list[tuple[str, int]] = []
        self.bound: str | None = None

    def take(self, data: bytes) -> None:
        self.size += len(data)
        lines = (self.partial + data).split(b"\n")
        self.partial = lines.pop()
        for raw in lines:
            self._line(raw)
        if self.size > MAX_OUTPUT:
            self.bound = (f"the program makes more than {MAX_OUTPUT // 2**20} MB of canonical "
                          "calls (an endless loop?)")
        elif self.motions > MAX_MOTIONS:
            self.bound = (f"the program makes more than {MAX_MOTIONS:,} motions, the most a "
                          "path may have (an endless loop?)")

    def _line(self, raw: bytes) -> None:
        text = raw.decode("latin-1")
        call = _CALL.match(text)
        if call:
            self.motions += call.group(2) in _MOTIONS
            if MARK.encode() in raw:
                mark = re.search(rf'COMMENT\("{MARK} (\d+)"\)', text)
                self.line = int(mark.group(1)) if mark else self.line
            self.chunks.append(raw)
        elif text.strip() and text.strip() != "executing":
            self.errors.append((text.strip(), self.line))
            if len(self.errors) >= 2:  # the message and the block it names
                self.bound = ""

    def finish(self) -> None:
        if self.partial:
            self._line(self.partial)
            self.partial = b""


def _run(exe: str, env: dict, work: Path, timeout: float) -> tuple[str | None, str]:
    """Run rs274 in ``work``: (its first error with the line it names, or None; the calls).

    rs274 reports an error and goes on, and a program without an end makes it repeat that
    error forever: it is stopped at the first error, or at a bound.
    """
    from pmwm_pin.support.processes import die_with_parent, signals_deferred

    line_buffered = ["stdbuf", "-oL"] if shutil.which("stdbuf") else []
    with signals_deferred():  # a signal inside the fork's callbacks is printed, not raised
        proc = subprocess.Popen([*line_buffered, exe, "-i", "pmwm.ini", "-t", "tool.tbl",
                                 "-n", "0", "-g", "program.ngc"], cwd=work, env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, start_new_session=True,
                                preexec_fn=die_with_parent)
    out = _Output()
    try:
        _read(proc, out, timeout)
    finally:  # on a bound, an error, Ctrl-C or SIGTERM alike: rs274 ends now
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stdout.close()
    if out.bound is None:  # it ended by itself: its last line is whole (else cut by the kill)
        out.finish()
    if out.errors:
        message, line = out.errors[0]
        return (f"line {line}: " if line else "") + message, ""
    if out.bound:
        return out.bound, ""
    if proc.returncode != 0:
        return f"the interpreter stopped (exit {proc.returncode})", ""
    return None, b"\n".join(out.chunks).decode("latin-1")


def _read(proc, out: _Output, timeout: float) -> None:
    """Read rs274's output into ``out`` until it ends, passes a bound or runs past ``timeout``."""
    import selectors
    import time

    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ, out.take)
        while sel.get_map() and out.bound is None:
            left = deadline - time.monotonic()
            if left <= 0:
                out.bound = f"the interpreter ran past {timeout:g} s (an endless loop?)"
                return
            for key, _ in sel.select(min(left, 1.0)):
                _take(sel, key)


def _take(sel, key) -> None:
    """Read what a pipe of rs274 holds into its handler; unregister it at its end."""
    data = os.read(key.fd, 1 << 20)
    if data:
        key.data(data)
    else:
        sel.unregister(key.fileobj)


def parse_calls(text: str) -> list[Call]:
    """Canonical calls from rs274's output, tagged with the line of the last mark comment."""
    calls, line = [], 0
    for raw in text.splitlines():
        m = _CALL.match(raw)
        if not m:
            if raw.strip():  # a line pmwm cannot read: refused by the tool path, not lost
                calls.append(Call(raw.strip(), (), line, None))
            continue
        n_word, name, args = m.groups()
        if name == "COMMENT":
            mark = re.fullmatch(rf'"{MARK} (\d+)"', args.strip())
            if mark:
                line = int(mark.group(1))
                continue
        parts = tuple(a.strip() for a in args.split(",")) if args.strip() else ()
        calls.append(Call(name, parts, line, None if set(n_word) == {"."} else n_word))
    return calls
