"""``results.jsonl``: every record of a search, appended as it arrives, read back to resume."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.support.files import read_input
from pmwm_pin.support.folders import add_to_manifest
from pmwm_pin.tasks.optimize.space import OBJECTIVES

_ID = re.compile(r"r(\d+)-(\d+)")


def order(record: dict) -> tuple[int, int]:
    """The evaluation order of a record: (generation, index) from its id ``r<g>-<k>``."""
    g, k = _ID.fullmatch(record["id"]).groups()
    return int(g), int(k)


def _number(value: object) -> bool:
    """A finite real number as JSON gives it (a bool is not one)."""
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value))


def record_problem(rec: object) -> str | None:
    """What keeps ``rec`` from being a record as :func:`evaluate_candidate` writes it, or None."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    problem = _head_problem(rec)
    if problem or rec["status"] == "ok":
        return problem or _objectives_problem(rec.get("objectives"))
    if not _number(rec.get("violation")) or rec["violation"] < 0:
        return f"violation {rec.get('violation')!r} is not a finite number >= 0"
    return None


def _table_of_numbers(value: object) -> bool:
    """A JSON table of names to finite numbers."""
    return isinstance(value, dict) and all(isinstance(k, str) and _number(v)
                                           for k, v in value.items())


def _head_problem(rec: dict) -> str | None:
    """What is wrong with the fields every record has: id, status, params, reason, seconds."""
    if not isinstance(rec.get("id"), str) or _ID.fullmatch(rec["id"]) is None:
        return f"id {rec.get('id')!r} is not r<generation>-<index>"
    if rec.get("status") not in ("ok", "failed"):
        return f"status {rec.get('status')!r} is not 'ok' or 'failed'"
    if not _table_of_numbers(rec.get("params")):
        return "params is not a table of finite numbers"
    if not isinstance(rec.get("reason", ""), str):
        return f"reason {rec['reason']!r} is not text"
    if "seconds" in rec and not _number(rec["seconds"]):
        return f"seconds {rec['seconds']!r} is not a finite number"
    return None


def _objectives_problem(objectives: object) -> str | None:
    """What is wrong with a record's objectives (the four, each a finite number), or None."""
    if not isinstance(objectives, dict) or set(objectives) != set(OBJECTIVES):
        return f"objectives are not the four of {', '.join(OBJECTIVES)}"
    bad = next((k for k in OBJECTIVES if not _number(objectives[k])), None)
    return None if bad is None else \
        f"objective {bad!r} is {objectives[bad]!r}, not a finite number"


def stored_search(path: Path) -> dict | None:
    """The search a results file holds (its first line's fingerprint, parsed), or None.

    None when there is no regular file there, or its first line is not a fingerprint.
    """
    try:
        if not path.is_file():
            return None
        with open(path, "rb") as f:
            stored = json.loads(json.loads(f.readline())["search"])
    except (ValueError, KeyError, TypeError, OSError):
        return None
    return stored if isinstance(stored, dict) else None


def _record(path: Path, number: int, line: bytes) -> tuple[str, dict]:
    """Line ``number`` of a results file as (id, record); else why it is not one."""
    try:
        rec, problem = json.loads(line), None
    except UnicodeDecodeError:
        rec, problem = None, "not UTF-8"
    except json.JSONDecodeError:
        rec, problem = None, "not JSON"
    problem = problem or record_problem(rec)
    if problem:
        raise InvalidInput("results", f"{path} line {number} is not a candidate "
                           f"record ({problem}): {line[:60].decode(errors='replace')!r}")
    return rec["id"], rec


class ResultsFile:
    """``results.jsonl``: one JSON record a line, appended and flushed as results arrive.

    The first line holds the search's fingerprint; a file of another search is refused, and
    so is a line that is not a record (named by its number). A last line cut by an
    interruption (no newline) is dropped from the file before anything is appended, and that
    candidate is evaluated again.
    """

    def __init__(self, path: Path, fingerprint: str):
        self.path = Path(path)
        self.records = self.check(self.path, fingerprint)
        if not (self.path.exists() and self._drop_cut_line()):  # new, or nothing whole yet
            self.path.parent.mkdir(exist_ok=True)
            # the manifest first: a run stopped in between leaves a folder that is its own
            add_to_manifest(self.path.parent, "optimize", self.path.name)
            self._append({"search": fingerprint})

    @staticmethod
    def check(path: Path, fingerprint: str) -> dict[str, dict]:
        """The records of an existing results file (empty when there is none), validated."""
        path = Path(path)
        if not path.exists():
            return {}
        data = read_input(path, "results", limit=2**40)  # a regular file; its size is the search's
        lines = data.split(b"\n")
        lines.pop()  # "" after a final newline; else a line cut by an interruption
        if not lines:  # empty, or only a cut first line: a search that wrote nothing yet
            return {}
        try:
            head = json.loads(lines[0])
        except ValueError:  # not JSON, or not UTF-8
            head = None
        if not isinstance(head, dict) or head.get("search") != fingerprint:
            raise InvalidInput("results", f"{path} belongs to another search; use another "
                               "output folder")
        return dict(_record(path, number, line) for number, line in
                    enumerate(lines[1:], start=2))

    def _drop_cut_line(self) -> bool:
        """Drop a last line cut by an interruption; whether a complete line is left."""
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with self.path.open("r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)
        return b"\n" in data

    def _append(self, obj: dict) -> None:
        with self.path.open("a") as fh:
            fh.write(json.dumps(obj, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def add(self, record: dict) -> None:
        """Store and append a record."""
        self.records[record["id"]] = record
        self._append(record)
