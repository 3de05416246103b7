"""The parser class of ``pmwm`` and the flags several commands share (``parents=``).

:class:`Parser` keeps the flags it is given in ``flags`` (its parents', its own, its
groups'), so what a command takes is read from pmwm's own record, not from argparse's
private attributes.
"""

from __future__ import annotations

import argparse
from dataclasses import fields

from pmwm_pin.design.parameters import CASES, Design
from pmwm_pin.exceptions import UsageError
from pmwm_pin.task import DEFAULT_TASK, Task, task_fields
from pmwm_pin.validation import real


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump, exit code 2) and its flags recorded.

    ``flags``: every flag the parser takes (argparse Actions: parents' first), ``--help``
    included; ``commands`` (on ``pmwm`` itself): each command's parser by name.
    """

    def __init__(self, *args, parents=(), **kwargs):
        self.flags: list[argparse.Action] = []
        self.commands: dict[str, Parser] = {}
        super().__init__(*args, parents=parents, **kwargs)
        for parent in parents:
            self.flags.extend(getattr(parent, "flags", ()))

    def error(self, message: str) -> None:  # noqa: D102 - argparse API
        raise UsageError(message)

    def add_argument(self, *args, **kwargs) -> argparse.Action:  # noqa: D102 - argparse API
        action = super().add_argument(*args, **kwargs)
        self.flags.append(action)
        return action

    def add_argument_group(self, *args, **kwargs):  # noqa: D102 - argparse API
        return self._recorded(super().add_argument_group(*args, **kwargs))

    def add_mutually_exclusive_group(self, **kwargs):  # noqa: D102 - argparse API
        return self._recorded(super().add_mutually_exclusive_group(**kwargs))

    def _recorded(self, group):
        """``group`` with the flags added to it recorded in ``flags`` too."""
        add = group.add_argument

        def add_argument(*args, **kwargs) -> argparse.Action:
            action = add(*args, **kwargs)
            self.flags.append(action)
            return action

        group.add_argument = add_argument
        return group


def _described(f) -> str:
    """A parameter's or setting's help: its text and, unless a pure number or a switch, unit."""
    unit = f.metadata["unit"]  # its own description (design/parameters.py, task.py)
    return f"{f.metadata['help']} [{unit}]" if unit not in ("1", "") else f.metadata["help"]


def _given(args: argparse.Namespace, prefix: str) -> dict[str, object]:
    """The flags of ``prefix`` given (not None), by the name after the prefix."""
    return {k[len(prefix):]: v for k, v in vars(args).items()
            if k.startswith(prefix) and v is not None}


def design_parent() -> argparse.ArgumentParser:
    """The design flags every command that builds a robot takes (``parents=``)."""
    p = Parser(add_help=False)
    p.add_argument("--case", default="II", help=f"design case of Table I ({', '.join(CASES)}); "
                   "default II")
    g = p.add_argument_group("design parameters (SI), overriding the case's")
    case_ii = Design.case("II")
    for f in fields(Design):
        if f.name == "name":
            continue
        flag = "--" + f.name.replace("_", "-")
        value = getattr(case_ii, f.name)
        what = _described(f)
        if f.name.endswith("_range"):
            g.add_argument(flag, dest=f"design_{f.name}", nargs=2, type=float,
                           metavar=("LOWER", "UPPER"), default=None,
                           help=f"{what}; default from --case (II: "
                           f"{value[0]:.6g} {value[1]:.6g})")
        else:
            g.add_argument(flag, dest=f"design_{f.name}", type=float, metavar="X", default=None,
                           help=f"{what}; default from --case (II: {value:.6g})")
    return p


def task_parent(command: str) -> argparse.ArgumentParser:
    """The task settings ``command`` takes as flags (``parents=``), from :class:`Task` itself.

    Each flag is the setting's name with dashes, its help the setting's text, unit and
    default; a switch that is on by default is turned off by ``--no-<name>``.
    """
    p = Parser(add_help=False)
    g = p.add_argument_group("task and analysis settings (SI)")
    for f in task_fields(command):
        flag, default, what = f.name.replace("_", "-"), getattr(DEFAULT_TASK, f.name), _described(f)
        if f.metadata["bounds"] is None:
            g.add_argument(f"--no-{flag}", dest=f"task_{f.name}", action="store_false",
                           default=None, help=f"do not {what} (default: done)")
        else:
            kind = int if f.type == "int" else float
            g.add_argument(f"--{flag}", dest=f"task_{f.name}", type=kind, metavar="X",
                           default=None, help=f"{what}; default {default:g}")
    return p


def task_settings(args: argparse.Namespace) -> dict[str, object]:
    """The task settings given as flags, by name (those not given left out)."""
    return _given(args, "task_")


def task_from(args: argparse.Namespace) -> Task:
    """The task of the flags given, the defaults for the rest (each checked, named)."""
    return Task(**task_settings(args))


def _file_parent(flag: str, text: str) -> argparse.ArgumentParser:
    p = Parser(add_help=False)
    p.add_argument(flag, metavar="FILE", help=text)
    return p


def identified_parent() -> argparse.ArgumentParser:
    """``--identified FILE``: the bodies of ``pmwm identify fit`` instead of the drawing's."""
    return _file_parent("--identified", "identified.json of pmwm identify fit: the robot's "
                        "bodies (and payload) are the identified ones; default: the drawing's")


def calibration_parent() -> argparse.ArgumentParser:
    """``--calibration FILE``: the machine as built (``pmwm calibrate fit``)."""
    return _file_parent("--calibration", "calibration.json of pmwm calibrate fit: the "
                        "kinematics of the machine as built (encoder readings that put the "
                        "real tool where asked); default: the drawing")


def steps_flags(p: argparse.ArgumentParser, command: str, what: str) -> None:
    """The flags of a command of two steps (plan, fit): ``--validate`` and the outputs'."""
    p.add_argument("--validate", metavar="HELDOUT.csv", help=f"fit: held-out {what} of the "
                   "same form; default none")
    p.add_argument("--seed", type=int, default=0, help="random seed (≥ 0); default 0")
    p.add_argument("--output", default=command, help=f"results folder; default {command}/")
    p.add_argument("--no-figures", action="store_true", help="skip figures/ (default: drawn)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")


def plan_or_fit(args: argparse.Namespace, given: str | None, command: str, what: str) -> Design:
    """The design of a command of two steps, once its input and output folder are checked.

    ``fit`` takes the file ``given`` (``what`` names it), ``plan`` none.
    """
    from pmwm_pin.exceptions import UsageError
    from pmwm_pin.support.folders import check_output_folder

    if (args.action == "fit") != (given is not None):
        raise UsageError(f"{command} fit takes {what}, {command} plan none")
    design = design_from(args)
    check_output_folder(args.output, command, replace=True)
    return design


def json_parent() -> argparse.ArgumentParser:
    """``--json``."""
    p = Parser(add_help=False)
    p.add_argument("--json", action="store_true", help="print JSON instead of tables "
                   "(default: tables)")
    return p


def design_from(args: argparse.Namespace) -> Design:
    """The design of ``--case`` with the design flags given applied."""
    return Design.case(args.case, **_given(args, "design_"))


def bounded(flag: str, value: float, lo: float, hi: float, *, lo_open: bool = False) -> float:
    """``value`` of ``flag`` checked to be finite and in [lo, hi] ((lo, hi] with lo_open)."""
    return real(flag, value, lo, hi, lo_open=lo_open)
