"""The copy of a program rs274 runs: each line marked, splines captured, meaning unchanged.

rs274 does not print the source line of a call. The copy has a comment line
``(pmwm-line N)`` before each line N (not before ``%`` lines, nor blank ones); rs274
reports each comment as it executes it, which ties every later call to its line. The lines
themselves are untouched (a comment-only line does nothing; a block keeps its length, its
comments and its bytes: a ``;`` inside a comment, a 252-character line, Latin-1), but for
what would read the copy's own line numbers or be taken for an error (:func:`_own_line`):
``#<_line>`` gets the program's number, and a ``(PRINT, …)`` comment becomes ``(DEBUG, …)``.
Spline lines get the lines that print their words (:mod:`.spline`).
"""

from __future__ import annotations

import re

from pmwm_pin.tasks.nc.block import block_words, code_of, g_codes, segments

MARK = "pmwm-line"  #: the marks' first word


def marked(data: bytes) -> tuple[bytes, list[int]]:
    """The program with a line ``(pmwm-line N)`` before each of its non-blank lines N.

    Not before ``%`` lines (a first ``%`` must stay the program's first line); a UTF-8
    byte-order mark is dropped. The lines themselves are kept byte for byte, but for
    ``#<_line>`` (the line's own number, which the copy would change: :func:`_own_line`).
    A spline's lines (G5, G5.1, G5.2 and its control points, G5.3) and G87 get, after their
    mark, the lines that print their words (:func:`.spline.capture_lines`). Returns the
    copy and, for each of its lines, the program's line it stands for.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    out, origin = [], []
    nurbs = False  # between a G5.2 and its G5.3, in the text's order
    for number, line in enumerate(data.split(b"\n"), start=1):
        stripped = line.strip()
        if stripped and not stripped.startswith(b"%"):
            text = line.decode("latin-1")
            captured, nurbs = _spline_capture(text, nurbs)
            added = [f"({MARK} {number})".encode(), *(c.encode() for c in captured)]
            out.extend(added)
            origin.extend([number] * len(added))
            if _LINE.search(text) or _PRINT.search(text):
                line = _own_line(text, number).encode("latin-1")
        out.append(line)
        origin.append(number)
    return b"\n".join(out) + (b"" if data.endswith(b"\n") else b"\n"), origin


_LINE = re.compile(r"#\s*<\s*_\s*l\s*i\s*n\s*e\s*>", re.IGNORECASE)
_SUBSTITUTING = re.compile(r"\(\s*(debug|print|log)\s*,", re.IGNORECASE)
_PRINT = re.compile(r"\(\s*print\s*,", re.IGNORECASE)
_FORMAT = re.compile(r"%\.(\d)f")


def _own_line(text: str, number: int) -> str:
    """A line as its copy must read for rs274 to do what it does with the line itself.

    ``#<_line>`` is replaced by the line's number in the program: ``[N]`` in its code,
    and N as rs274 prints a parameter (``%f``, or a comment's own ``%.<d>f``) in the
    comments it substitutes (DEBUG, PRINT, LOG). A ``(PRINT, …)`` comment becomes
    ``(DEBUG, …)`` (the same length): rs274 writes PRINT's text where it writes its errors,
    DEBUG's as a MESSAGE call, which moves nothing.
    """
    out = []
    for kind, part in segments(text):
        if kind == "code":
            part = _LINE.sub(f"[{number}]", part)
        elif kind == "comment" and _SUBSTITUTING.match(part):
            digits = _FORMAT.search(part)
            shown = f"{number:.{int(digits.group(1))}f}" if digits else f"{number:f}"
            part = _LINE.sub(shown, part)
            if _PRINT.match(part):
                at = part.lower().index("print")
                part = part[:at] + "DEBUG" + part[at + 5:]
        out.append(part)
    return "".join(out)


_SPLINE_HINT = re.compile(r"g0*(5(\.[123])?|87)(?![0-9])")


def _spline_capture(line: str, nurbs: bool) -> tuple[list[str], bool]:
    """The capture lines of a program line, and whether a G5.2 NURBS goes on after it."""
    from pmwm_pin.tasks.nc import spline

    code = code_of(line)
    if not (nurbs or _SPLINE_HINT.search(code)):
        return [], nurbs
    try:
        words = block_words(code)
    except ValueError:  # not a block pmwm can split: its spline, if any, is refused
        return [], nurbs
    if 87 in g_codes(words):
        return [f"(DEBUG, {spline.TAG} G87 inc 0)"], nurbs
    kind = spline.spline_code(words)
    if kind is None and nurbs and any(w in "xyp" for w, _ in words):
        kind = "5.2"  # a control point of the NURBS going on
    if kind is None:
        return [], nurbs
    return spline.capture_lines(words, kind, code.startswith("/")), \
        {"5.2": True, "5.3": False}.get(kind, nurbs)
