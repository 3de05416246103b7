"""An RS274NGC line as rs274 reads it: its comments, its code, its words.

Enough of rs274's reading for the copy of a program pmwm runs (:mod:`.marking`) and the
spline captures (:mod:`.spline`): comments ``(…)`` and ``;…``, blanks dropped and the case
folded in the code, and each word's letter and real value (a number, a parameter, an
expression or a function) as written.
"""

from __future__ import annotations

import re

_FUNCTIONS = ("abs", "acos", "asin", "atan", "cos", "exp", "fix", "fup", "round", "ln",
              "sin", "sqrt", "tan", "exists")
NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)")  #: a number as written


def segments(line: str) -> list[tuple[str, str]]:
    """A program line cut as rs274 reads it, in order; the texts put together are the line.

    Pieces (``"code"``, text), (``"comment"``, ``(…)``) and (``"rest"``, ``;…``).
    A comment runs to its ``)`` (or the line's end: no nesting, a ``;`` inside it is its
    text); a ``;`` outside one comments out the rest of the line.
    """
    out, i = [], 0
    while i < len(line):
        if line[i] == "(":
            end = line.find(")", i)
            end = len(line) if end < 0 else end + 1
            out.append(("comment", line[i:end]))
        elif line[i] == ";":
            end = len(line)
            out.append(("rest", line[i:]))
        else:
            end = min((k for k in (line.find("(", i), line.find(";", i)) if k >= 0),
                      default=len(line))
            out.append(("code", line[i:end]))
        i = end
    return out


def code_of(line: str) -> str:
    """A program line's code as rs274 reads it: comments out, no blanks, lower case."""
    code = "".join(text for kind, text in segments(line) if kind == "code")
    return "".join(ch for ch in code.lower() if not ch.isspace())


def _bracket_end(code: str, i: int) -> int:
    """The index after the ``]`` closing the ``[`` at ``i``."""
    depth = 0
    for k in range(i, len(code)):
        depth += {"[": 1, "]": -1}.get(code[k], 0)
        if depth == 0:
            return k + 1
    raise ValueError("unbalanced [")


def _function_end(code: str, i: int, name: str) -> int:
    """The index after the function ``name[...]`` at ``i`` (``atan[...]/[...]`` whole)."""
    end = _bracket_end(code, i + len(name))
    if name == "atan" and code.startswith("/[", end):
        end = _bracket_end(code, end + 1)
    return end


def _value_end(code: str, i: int) -> int:
    """The index after the real value starting at ``i``.

    A number, parameter, expression or function, as rs274's ``read_real_value`` reads one.
    """
    if i >= len(code):
        raise ValueError("a word without a value")
    if code[i] in "+-":
        return _value_end(code, i + 1)
    if code[i] == "[":
        return _bracket_end(code, i)
    if code[i] == "#":
        if code[i + 1:i + 2] == "<":
            return code.index(">", i) + 1
        return _value_end(code, i + 1)
    name = next((f for f in _FUNCTIONS if code.startswith(f + "[", i)), None)
    if name is not None:
        return _function_end(code, i, name)
    number = NUMBER.match(code, i)
    if not number:
        raise ValueError(f"no value at {code[i:i + 10]!r}")
    return number.end()


def block_words(code: str) -> list[tuple[str, str]]:
    """The words of a line's code (:func:`code_of`): (letter, value as written).

    A leading block delete ``/`` and an N word are skipped like any other word.
    """
    i = 1 if code.startswith("/") else 0
    out = []
    while i < len(code):
        letter = code[i]
        if not letter.isalpha():
            raise ValueError(f"no word at {code[i:i + 10]!r}")
        end = _value_end(code, i + 1)
        out.append((letter, code[i + 1:end]))
        i = end
    return out



def g_codes(words: list[tuple[str, str]]) -> set[float]:
    """The G codes a block gives as literal numbers (to a tenth: 5.1, 87, 91)."""
    return {round(float(v), 1) for w, v in words if w == "g" and NUMBER.fullmatch(v)}
