"""Fuzz the ``pmwm`` command line for as long as you like.

Random command lines from the commands' own flags, with values drawn from numbers, edge
values (nan, inf, 1e308, -0, huge integers), text, paths to a file, a folder of the user's,
a FIFO and a missing folder. Each runs in-process in a scratch folder. A run fails the fuzz
when ``main`` raises, exits with anything but 0 or 2, prints more or less than one line on
stderr when it exits 2, or changes the scratch folder while exiting 2. Commands that do long
work when given good input (workspace, dynamics, optimize, study, view) always get one value
that no flag accepts, so every case ends in milliseconds.

    python tools/fuzz.py --seconds 600 --seed 1

Exits 1 with the failing command lines (and the reason) if any failed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import random
import tempfile
import time
from pathlib import Path

from pmwm_pin.cli import build_parser, main

NUMBERS = ["0", "-0", "1", "-1", "0.5", "1.3", "2.5", "1e-9", "1e308", "-1e308", "1e400",
           "nan", "inf", "-inf", "1+2j", "0x10", "1_000", "", " ", "abc", "--", "10**3",
           str(2**70), "1e-320"]
ALWAYS_BAD = ["nan", "inf", "-inf", "abc", "1+2j"]
PATHS = ["out.file", "mine", "mine.txt", "pipe", "/nonexistent/x", ".", "..", "/dev/null",
         "/dev/full", "link", "x.png", "x.pdf", "x.jpg", "cfg.toml", "cfg.yaml"]
SLOW = {"workspace", "dynamics", "optimize", "study", "view", "export", "nc"}


def _commands():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = {}
    for name, p in sub.choices.items():
        flags = []
        for action in p._actions:
            if not action.option_strings or isinstance(action, argparse._HelpAction):
                continue
            n = action.nargs if isinstance(action.nargs, int) else (0 if action.nargs == 0
                                                                    else 1)
            flags.append((action.option_strings[-1], n, action.type is float or
                          action.type is int))
        out[name] = flags
    return out


def _value(rng: random.Random, numeric: bool) -> str:
    pool = NUMBERS if numeric or rng.random() < 0.2 else PATHS + ["I", "II", "III", "IV"]
    return rng.choice(pool)


def _line(rng: random.Random, commands) -> list[str]:
    name = rng.choice(list(commands))
    argv = [name]
    flags = commands[name]
    for _ in range(rng.randint(0, 5)):
        flag, n, numeric = rng.choice(flags)
        argv.append(flag)
        argv += [_value(rng, numeric) for _ in range(n if rng.random() < 0.9 else
                                                      rng.randint(0, 3))]
    if name in SLOW:
        numeric = [f for f in flags if f[2] and f[1] >= 1]
        flag, n, _ = rng.choice(numeric)
        argv += [flag] + [rng.choice(ALWAYS_BAD) for _ in range(n)]
    if rng.random() < 0.05:
        argv.append(rng.choice(["--bogus", "-x", "extra"]))
    return argv


def _scratch(folder: Path) -> None:
    (folder / "mine").mkdir()
    (folder / "mine" / "thesis.tex").write_text("the user's")
    (folder / "mine.txt").write_text("the user's")
    os.mkfifo(folder / "pipe")
    (folder / "link").symlink_to(folder / "mine.txt")
    (folder / "cfg.toml").write_text("force = true\n")
    (folder / "cfg.yaml").write_text("designs: 5\n")


def _tree(folder: Path):
    out = []
    for p in sorted(folder.rglob("*")):
        if p.is_symlink() or p.is_fifo():
            out.append((str(p), "special"))
        elif p.is_file():
            out.append((str(p), p.read_bytes()))
        else:
            out.append((str(p), "dir"))
    return out


def check(argv: list[str], folder: Path) -> str | None:
    """Run one command line in ``folder``; the reason it fails the fuzz, or None."""
    before = _tree(folder)
    err, out = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            code = main(argv)
    except BaseException as exc:  # noqa: BLE001 - anything escaping main is the finding
        return f"raised {type(exc).__name__}: {exc}"
    lines = err.getvalue().strip().splitlines()
    if code not in (0, 2):
        return f"exit {code}"
    if code == 2:
        if len(lines) != 1 or not lines[0].startswith("pmwm: error: "):
            return f"stderr {err.getvalue()!r}"
        if _tree(folder) != before:
            return "changed the folder while failing"
    return None


def run(seconds: float, seed: int) -> int:
    """Fuzz for ``seconds`` from ``seed``; print the summary; 1 if anything failed."""
    rng = random.Random(seed)
    commands = _commands()
    failures, count = [], 0
    deadline = time.monotonic() + seconds
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _scratch(folder)
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            while time.monotonic() < deadline:
                argv = _line(rng, commands)
                reason = check(argv, folder)
                count += 1
                if reason:
                    failures.append((argv, reason))
                for p in folder.iterdir():  # what a successful urdf -o wrote
                    if p.name == "out.file" or p.suffix in (".png", ".pdf"):
                        p.unlink()
        finally:
            os.chdir(cwd)
    print(f"{count} command lines, {len(failures)} failures (seed {seed})")
    for argv, reason in failures[:50]:
        print(f"  pmwm {' '.join(argv)}  ->  {reason}")
    return 1 if failures else 0


def main_() -> int:
    """The script's command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0, help="how long to fuzz; default 60")
    p.add_argument("--seed", type=int, default=0, help="random seed; default 0")
    args = p.parse_args()
    return run(args.seconds, args.seed)


if __name__ == "__main__":
    raise SystemExit(main_())
