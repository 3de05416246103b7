"""The study's settings: :class:`StudyConfig`, from arguments, a mapping or a TOML/YAML file."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from pmwm_pin.analysis.workspace import sweep_axes
from pmwm_pin.design.parameters import CASES, Design
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.support.files import file_name_part, read_settings
from pmwm_pin.task import DEFAULT_TASK, Task
from pmwm_pin.validation import text_list


@dataclass(frozen=True)
class StudyConfig:
    """What the study studies, how, and where it writes (SI units). Defaults are the paper's.

    Attributes:
        designs: name -> design; default the three cases of Table I.
        task: the machining task and the analysis settings (:class:`pmwm_pin.task.Task`).
        output: output folder.
    """

    designs: Mapping[str, Design] = field(
        default_factory=lambda: {c: Design.case(c) for c in CASES})
    task: Task = DEFAULT_TASK
    output: Path = Path("study")

    def __post_init__(self) -> None:
        if not isinstance(self.task, Task):
            raise InvalidInput("task", f"expected a Task, got {self.task!r}")
        if not isinstance(self.output, str | os.PathLike) or str(self.output) == "":
            raise InvalidInput("output", f"must be a folder path, got {self.output!r}")
        if not isinstance(self.designs, Mapping) or not self.designs:
            raise InvalidInput("cases", "no design to study")
        seen: dict[str, str] = {}
        for name, design in self.designs.items():
            _check_design_name(name, design)
            folded = str(name).casefold()
            if folded in seen:
                raise InvalidInput(f"designs.{name}", f"differs from design {seen[folded]!r} "
                                   "only in case; their files would collide: rename one")
            seen[folded] = name
            sweep_axes(design, self.task.sweep_spacing, "sweep_spacing")  # its size, first
        object.__setattr__(self, "output", Path(self.output))

    @classmethod
    def from_file(cls, path: str | os.PathLike, **overrides) -> StudyConfig:
        """Read a TOML or YAML file (see ``README``); ``overrides`` win over the file.

        Keys: ``output``, the task's settings (:class:`~pmwm_pin.task.Task`, by name),
        ``cases`` (names of Table I) and ``designs`` (name -> parameters, optionally
        ``case = "II"`` as the starting point).
        """
        data = read_settings(path, "--config")
        return cls.from_mapping({**data, **{k: v for k, v in overrides.items()
                                            if v is not None}})

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> StudyConfig:
        """Build from a mapping of settings (unknown keys are rejected by name)."""
        settings = {f.name for f in fields(Task)}
        known = settings | {"cases", "designs", "output"}
        for key in data:
            if key not in known:
                raise InvalidInput(f"config key {key!r}",
                                   f"unknown; valid: {', '.join(sorted(known))}")
        kwargs: dict[str, object] = {k: v for k, v in data.items() if k == "output"}
        kwargs["task"] = Task.from_mapping({k: v for k, v in data.items() if k in settings})
        if "cases" in data or "designs" in data:  # exactly these: none is no study
            kwargs["designs"] = {**_cases(data.get("cases", [])),
                                 **_designs(data.get("designs", {}))}
        return cls(**kwargs)


def _cases(names: object) -> dict[str, Design]:
    """The cases of Table I a config lists, by name (written as Table I writes them)."""
    designs: dict[str, Design] = {}
    for name in text_list("config key 'cases'", names):
        if name not in CASES:
            raise InvalidInput("cases", f"{name!r} is not a case of Table I; "
                               f"the cases are {', '.join(CASES)}, written so")
        if name in designs:
            raise InvalidInput("cases", f"{name!r} is given twice")
        designs[name] = Design.case(name)
    return designs


def _designs(table: object) -> dict[str, Design]:
    """A config's own designs: name -> parameters (``case = "II"`` their starting point)."""
    if not isinstance(table, Mapping):
        raise InvalidInput("config key 'designs'", "expected a table of designs (name = "
                           f"{{parameters}}), got {type(table).__name__}")
    return {str(name): _design(str(name), params) for name, params in table.items()}


def _design(name: str, params: object) -> Design:
    """One design of a config's ``designs`` table (its name is not a case's)."""
    if name.casefold() in {c.casefold() for c in CASES}:
        raise InvalidInput(f"designs.{name}", "is the name of a case of Table I; a "
                           "design of your own needs its own name (list the case in "
                           "'cases' to study it as the paper gives it)")
    if not isinstance(params, Mapping):
        raise InvalidInput(f"designs.{name}", "expected a table of parameters, got "
                           f"{type(params).__name__}")
    params = dict(params)
    base = params.pop("case", None)
    start = Design.case(base).parameters() if base is not None else {}
    return replace(Design.from_mapping({**start, **params}), name=name)


def _check_design_name(name: object, design: object) -> None:
    """A design's name is usable in file names, and a case's name holds that case only.

    Raises:
        InvalidInput: naming the design and what is wrong.
    """
    file_name_part(name, "design name")
    if not isinstance(design, Design):
        raise InvalidInput(f"designs.{name}", f"expected a Design, got {design!r}")
    case = next((c for c in CASES if c.casefold() == name.casefold()), None)
    if case is None:
        return
    if name != case:
        raise InvalidInput(f"designs.{name}", f"is case {case} of Table I written otherwise; "
                           f"write {case!r}, or give a design of your own another name")
    if design != Design.case(case):
        raise InvalidInput(f"designs.{name}", f"has other parameters than case {case} of "
                           "Table I; a design of your own needs its own name")
