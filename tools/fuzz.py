"""Fuzz ``pmwm`` for as long as you like: its command line, and the files users bring.

``--surface cli`` (the default): random command lines from the commands' own flags, with
values drawn from numbers, edge values (nan, inf, 1e308, -0, huge integers), text, paths to
a file, a folder of the user's, a FIFO and a missing folder. Each runs in-process in a
scratch folder. A run fails the fuzz when ``main`` raises, exits with anything but 0 or 2,
prints more or less than one line on stderr when it exits 2, or changes the scratch folder
while exiting 2. Commands that do long work when given good input (workspace, dynamics,
optimize, study, view) always get one value that no flag accepts, so every case ends in
milliseconds.

The other surfaces mutate the malformed cases of ``tools/malformed.py`` at random (lines of
other cases spliced in, bytes changed, lines dropped or repeated) and hold each result to
the rule written there: ``bundle`` (a bundle damaged, then loaded), ``nc`` (programs),
``csv`` (CAM points), ``tools`` (tool tables), ``results`` (a search resumed from a
damaged results file), ``config`` (study configurations), ``reference`` (the tables of
``pmwm simulate --reference``), ``log`` (the logs of ``pmwm identify fit``),
``measurements`` (those of ``pmwm calibrate fit``), ``calibration`` (the calibration.json
of ``--calibration``), ``signals`` (Ctrl-C or SIGTERM at a
random moment of a long command: exit 130/143, one line, no process or temporary folder
left); ``all`` takes them in turn.

    python tools/fuzz.py --seconds 600 --seed 1 --surface all

Exits 1 with the failing cases (and the reason) if any failed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # malformed.py beside this file

import malformed as mf

from pmwm_pin.cli import build_parser

NUMBERS = ["0", "-0", "1", "-1", "0.5", "1.3", "2.5", "1e-9", "1e308", "-1e308", "1e400",
           "nan", "inf", "-inf", "1+2j", "0x10", "1_000", "", " ", "abc", "--", "10**3",
           str(2**70), "1e-320"]
ALWAYS_BAD = ["nan", "inf", "-inf", "abc", "1+2j"]
PATHS = ["out.file", "mine", "mine.txt", "pipe", "/nonexistent/x", ".", "..", "/dev/null",
         "/dev/full", "link", "x.png", "x.pdf", "x.jpg", "cfg.toml", "cfg.yaml"]
SLOW = {"workspace", "dynamics", "optimize", "study", "view", "export", "nc", "simulate",
        "identify", "calibrate"}


def _commands():
    parser = build_parser()
    out = {}
    for name, p in parser.commands.items():
        flags = []
        for action in p.flags:
            if not action.option_strings or "--help" in action.option_strings:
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


def check(argv: list[str], folder: Path) -> str | None:
    """Run one command line in ``folder``; the reason it fails the fuzz, or None."""
    return mf.check_command(argv, folder, None, codes=(0, 2))


class _Cli:
    """Random command lines (see the module's doc)."""

    def __init__(self, folder: Path):
        self.folder, self.commands = folder, _commands()
        _scratch(folder)

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        argv = _line(rng, self.commands)
        reason = check(argv, self.folder)
        for p in self.folder.iterdir():  # what a successful urdf -o wrote
            if p.name == "out.file" or p.suffix in (".png", ".pdf"):
                p.unlink()
        return f"pmwm {' '.join(argv)}", reason


class _Bundle:
    """A good bundle, damaged at random (one of the known damages, then random bytes)."""

    def __init__(self, folder: Path):
        import pmwm_pin

        self.folder, self.good = folder, folder / "good"
        pmwm_pin.export(pmwm_pin.Design.case("II"), self.good)

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        copy = self.folder / "damaged"
        mf.remove_quietly(copy)
        shutil.copytree(self.good, copy)
        what = []
        if rng.random() < 0.5:
            name, damage = rng.choice(mf.BUNDLE_DAMAGES)
            damage(copy)
            what.append(name)
        if not what or rng.random() < 0.5:
            with contextlib.suppress(FileNotFoundError, IndexError):
                what.append(mf.mutate_bundle(copy, rng))
        return f"bundle: {'; '.join(what)}", mf.check_bundle(copy)


def _mutated(folder: Path, rng: random.Random, pool: list, file_name: str, owner: str,
             argv) -> tuple[str, bytes, str | None]:
    """A case of ``pool`` mutated into ``folder/file_name`` and run as ``argv(path, out)``
    (``out`` the command's output folder, removed first): (case name, bytes, reason)."""
    name, content = rng.choice(pool)
    data = mf.mutate_text(content, rng, pool)
    path = mf.write_input(folder / file_name, data)
    out = folder / owner
    mf.remove_quietly(out)
    return name, data, mf.check_command(argv(str(path), str(out)), folder, out, owner=owner)


class _Files:
    """A program or CAM file, mutated from the known cases, through ``pmwm nc``."""

    def __init__(self, folder: Path, pool: list, suffix: str):
        self.folder, self.pool, self.suffix = folder, pool, suffix
        if suffix == ".ngc":
            from pmwm_pin.tasks.nc import find_rs274

            find_rs274()  # InterpreterMissing says how to install it

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, data, reason = _mutated(
            self.folder, rng, self.pool, f"part{self.suffix}", "nc",
            lambda path, out: ["nc", path, "--output", out, "--quiet", "--no-collision"])
        return f"{name} mutated: {data[:120]!r}", reason


class _Table:
    """A table a command reads (``pool``'s cases mutated), through ``argv(path, out)``."""

    def __init__(self, folder: Path, pool: list, file_name: str, owner: str, argv,
                 label: str):
        self.folder, self.pool, self.file_name = folder, pool, file_name
        self.owner, self.argv, self.label = owner, argv, label

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, data, reason = _mutated(self.folder, rng, self.pool, self.file_name,
                                      self.owner, self.argv)
        return f"{self.label} {name} mutated: {data[:120]!r}", reason


def _references(folder: Path) -> _Table:
    return _Table(folder, mf.REFERENCE_TABLES, "reference.csv", "simulate",
                  lambda path, out: ["simulate", "--reference", path, "--duration", "0.02",
                                     "--output", out, "--quiet", "--no-figures"], "reference")


def _logs(folder: Path) -> _Table:
    return _Table(folder, mf.LOGS, "log.csv", "identify",
                  lambda path, out: ["identify", "fit", path, "--output", out, "--quiet",
                                     "--no-figures"], "log")


def _measurements(folder: Path) -> _Table:
    return _Table(folder, mf.MEASUREMENTS, "measured.csv", "calibrate",
                  lambda path, out: ["calibrate", "fit", path, "--output", out, "--quiet",
                                     "--no-figures"], "measurements")


class _Calibrations:
    """A calibration.json, mutated from the known cases, through ``pmwm urdf --calibration``."""

    def __init__(self, folder: Path):
        self.folder = folder

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, content = rng.choice(mf.CALIBRATIONS)
        data = mf.mutate_text(content, rng, mf.CALIBRATIONS)
        path = mf.write_input(self.folder / "calibration.json", data)
        out = self.folder / "built.urdf"
        mf.remove_quietly(out)
        reason = mf.check_command(["urdf", "--calibration", str(path), "-o", str(out)],
                                  self.folder, out)
        return f"calibration {name} mutated: {data[:120]!r}", reason


class _Tools:
    """A tool table mutated from the known cases, for a program that asks for T1 and G43."""

    def __init__(self, folder: Path):
        from pmwm_pin.tasks.nc import find_rs274

        find_rs274()
        self.folder = folder
        self.program = mf.write_input(folder / "tools.ngc", mf.TOOL_PROGRAM)

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, data, reason = _mutated(
            self.folder, rng, mf.TOOL_TABLES, "tools.tbl", "nc",
            lambda path, out: ["nc", str(self.program), "--tool-table", path, "--output",
                               out, "--quiet", "--no-collision"])
        return f"tool table {name} mutated: {data[:120]!r}", reason


class _Results:
    """A search resumed from a results file damaged at random."""

    ARGV = ["optimize", "--serial", "--evaluations", "2", "--no-study", "--quiet"]

    def __init__(self, folder: Path):
        self.folder, self.good = folder, folder / "search"
        code, _, err = mf.run_cli([*self.ARGV, "--output", str(self.good)])
        if code != 0:
            raise RuntimeError(f"the good search failed: {err}")
        lines = (self.good / "results.jsonl").read_text().splitlines()
        self.header, ok = lines[0], json.loads(lines[1])
        failed = {k: v for k, v in ok.items() if k != "objectives"}
        failed.update(status="failed", reason="made up", violation=0.1)
        self.cases = mf.results_damages(self.header, ok, failed)

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, data, _ = rng.choice(self.cases)
        if rng.random() < 0.5:
            data = mf.mutate_text(data, rng, [("", c[1]) for c in self.cases])
            name += " mutated"
        out = self.folder / "resumed"
        mf.remove_quietly(out)
        out.mkdir()
        shutil.copy(self.good / ".pmwm-manifest.json", out)
        (out / "results.jsonl").write_bytes(data)
        return f"results: {name}", mf.check_command([*self.ARGV, "--output", str(out)],
                                                    self.folder, out, owner="optimize")


class _Config:
    """A study configuration mutated from the known cases; a grid too fine is added last,
    so that one the mutation made valid is refused after every other check (no study runs).
    """

    def __init__(self, folder: Path):
        self.folder = folder
        (folder / "thesis.urdf").write_text("the user's")

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        name, text = rng.choice(mf.STUDY_CONFIGS)
        data = mf.mutate_text(text, rng, mf.STUDY_CONFIGS) + b"\nsweep_spacing = 1e-9\n"
        path = mf.write_input(self.folder / "study.toml", data)
        reason = mf.check_command(["study", "--config", str(path), "--quiet"], self.folder,
                                  None, codes=(2,))
        if (self.folder / "thesis.urdf").read_text() != "the user's":
            reason = "replaced the user's file"
        return f"config {name} mutated: {data[:120]!r}", reason


class _Signals:
    """Ctrl-C to the process group or SIGTERM, at a random moment of a long command."""

    def __init__(self, folder: Path):
        self.folder = folder
        mf.write_input(folder / "endless.ngc", "G21 F1000\no100 while [1]\nG1 X1\nG1 X0\n"
                                               "o100 endwhile\nM2\n")
        self.commands = [["study", "--cases", "II", "--output", "s", "--quiet"],
                         ["nc", "endless.ngc", "--output", "n", "--quiet"],
                         ["optimize", "--evaluations", "40", "--no-study", "--output", "o",
                          "--quiet"], ["export", "--output", "b"],
                         ["simulate", "--reference", "screw", "--engine", "mujoco",
                          "--duration", "5", "--output", "m", "--quiet"],
                         ["identify", "plan", "--output", "i", "--quiet"],
                         ["calibrate", "plan", "--output", "c", "--quiet"]]

    def case(self, rng: random.Random) -> tuple[str, str | None]:
        import signal
        import subprocess

        # from 0.25 s: before pmwm's first line runs (Python's own start and imports, ~70 ms
        # here, more on a loaded machine) a signal ends Python as it ends any program
        argv, sig, at = rng.choice(self.commands), rng.choice(["INT", "TERM"]), \
            rng.uniform(0.25, 3.0)
        tmp = self.folder / "tmp"
        mf.remove_quietly(tmp)
        tmp.mkdir()
        proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", *argv], cwd=self.folder,
                                env={**os.environ, "TMPDIR": str(tmp)},
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        time.sleep(at)
        if sig == "INT":
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=120)[1]
        what = f"SIG{sig} at {at:.2f} s to pmwm {' '.join(argv)}"
        expect = {"INT": (130, "pmwm: interrupted"), "TERM": (143, "pmwm: terminated")}[sig]
        if proc.returncode == 0:
            return what, None
        if proc.returncode not in (expect[0], 128 - expect[0]):
            return what, f"exit {proc.returncode}: {err[-300:]!r}"
        if err.strip().splitlines() != [expect[1]]:
            return what, f"stderr {err[-300:]!r}"
        time.sleep(3)
        left = [p.name for p in tmp.iterdir() if p.name != "dask-scratch-space"]
        return what, f"left {left} in the temporary folder" if left else None


SURFACES = {"cli": _Cli, "bundle": _Bundle, "nc": lambda f: _Files(f, mf.NC_PROGRAMS, ".ngc"),
            "csv": lambda f: _Files(f, mf.CSV_FILES, ".csv"), "tools": _Tools, "results": _Results,
            "config": _Config, "reference": _references, "log": _logs,
            "measurements": _measurements, "calibration": _Calibrations,
            "signals": _Signals}


def run(seconds: float, seed: int, surface: str = "cli") -> int:
    """Fuzz ``surface`` (or ``all`` in turn) for ``seconds`` from ``seed``; 1 if any failed."""
    rng = random.Random(seed)
    names = list(SURFACES) if surface == "all" else [surface]
    failures, counts = [], dict.fromkeys(names, 0)
    deadline = time.monotonic() + seconds
    with tempfile.TemporaryDirectory() as tmp:
        cwd, system_tmp = os.getcwd(), tempfile.tempdir
        (Path(tmp) / "tmp").mkdir()
        tempfile.tempdir = str(Path(tmp) / "tmp")  # what the cases leave there is theirs
        try:
            fuzzers = {}
            for name in names:
                (Path(tmp) / name).mkdir()
                os.chdir(Path(tmp) / name)
                fuzzers[name] = SURFACES[name](Path(tmp) / name)
            while time.monotonic() < deadline:
                for name in names:
                    os.chdir(Path(tmp) / name)
                    what, reason = fuzzers[name].case(rng)
                    counts[name] += 1
                    if reason:
                        failures.append((name, what, reason))
                    if time.monotonic() >= deadline:
                        break
        finally:
            os.chdir(cwd)
            tempfile.tempdir = system_tmp
    done = ", ".join(f"{n} {c}" for n, c in counts.items())
    print(f"{sum(counts.values())} cases ({done}), {len(failures)} failures (seed {seed})")
    for name, what, reason in failures[:50]:
        print(f"  [{name}] {what}  ->  {reason}")
    return 1 if failures else 0


def main_() -> int:
    """The script's command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0, help="how long to fuzz; default 60")
    p.add_argument("--seed", type=int, default=0, help="random seed; default 0")
    p.add_argument("--surface", choices=[*SURFACES, "all"], default="cli",
                   help="what to fuzz; default cli (see above)")
    args = p.parse_args()
    return run(args.seconds, args.seed, args.surface)


if __name__ == "__main__":
    raise SystemExit(main_())
