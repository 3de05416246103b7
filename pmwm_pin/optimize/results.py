"""``results.jsonl``: every record of a search, appended as it arrives, read back to resume."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from ..exceptions import InvalidInput
from ..files import add_to_manifest
from .space import OBJECTIVES

_ID = re.compile(r"r(\d+)-(\d+)")


def order(record: dict) -> tuple[int, int]:
    """The evaluation order of a record: (generation, index) from its id ``r<g>-<k>``."""
    g, k = _ID.fullmatch(record["id"]).groups()
    return int(g), int(k)


def _is_record(rec: object) -> bool:
    """A candidate record as :func:`evaluate_candidate` writes it."""
    return (isinstance(rec, dict) and isinstance(rec.get("id"), str)
            and _ID.fullmatch(rec["id"]) is not None
            and rec.get("status") in ("ok", "failed") and isinstance(rec.get("params"), dict)
            and (rec["status"] != "ok" or (isinstance(rec.get("objectives"), dict)
                                           and set(rec["objectives"]) == set(OBJECTIVES))))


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
        if self.path.exists():
            self._drop_cut_line()
        else:
            self.path.parent.mkdir(exist_ok=True)
            self._append({"search": fingerprint})
            add_to_manifest(self.path.parent, "optimize", self.path.name)

    @staticmethod
    def check(path: Path, fingerprint: str) -> dict[str, dict]:
        """The records of an existing results file (empty when there is none), validated."""
        path = Path(path)
        if not path.exists():
            return {}
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidInput("results", f"cannot read {path}: {exc}") from None
        lines = text.split("\n")
        lines.pop()  # "" after a final newline; else a line cut by an interruption
        try:
            head = json.loads(lines[0]) if lines else None
        except json.JSONDecodeError:
            head = None
        if not isinstance(head, dict) or head.get("search") != fingerprint:
            raise InvalidInput("results", f"{path} belongs to another search; use another "
                               "output folder")
        records: dict[str, dict] = {}
        for number, line in enumerate(lines[1:], start=2):
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                rec = None
            if not _is_record(rec):
                raise InvalidInput("results", f"{path} line {number} is not a candidate "
                                   f"record: {line[:60]!r}")
            records[rec["id"]] = rec
        return records

    def _drop_cut_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with self.path.open("r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def _append(self, obj: dict) -> None:
        with self.path.open("a") as fh:
            fh.write(json.dumps(obj, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def add(self, record: dict) -> None:
        """Store and append a record."""
        self.records[record["id"]] = record
        self._append(record)
