"""The ``pmwm`` command line: a thin layer over the library.

Every input and output is SI (m, rad, N, N·m). Errors print one line ``pmwm: error: …`` on
stderr and exit with code 2; nothing is written on error (files are written atomically, and
destinations are checked before the work). :mod:`.parser` builds the parser from
:mod:`.flags` (the parser class, the shared flags) and one module a command (:mod:`.urdf`,
:mod:`.ik`, :mod:`.fk`, :mod:`.workspace`, :mod:`.dynamics`, :mod:`.study`, :mod:`.optimize`,
:mod:`.export`, :mod:`.nc`, :mod:`.view`), which print through :mod:`.output`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence

from pmwm_pin.exceptions import InvalidInput, PmwmError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The ``pmwm`` argument parser (see :mod:`.parser`)."""
    from pmwm_pin.cli.parser import build_parser as build

    return build()


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every ``finally`` runs (servers, temps)."""


#: the signals received during this run of :func:`main` (an error after one is the signal's)
_RECEIVED: list[int] = []


def _on_sigterm(signum, frame) -> None:
    _RECEIVED.append(signum)
    raise _Terminated()


def _on_sigint(signum, frame) -> None:
    _RECEIVED.append(signum)
    raise KeyboardInterrupt


def _on_unraisable(unraisable) -> None:
    """A signal's exception that Python could not raise: delivered again, not printed.

    A handler runs between any two bytecodes, also inside a weakref callback or a
    ``__del__`` (importlib's module locks have one), where Python prints the exception as
    "ignored" and goes on. The signal is sent again to the main thread from a helper thread
    a moment later, once this hook has returned (sent from the main thread, the handler
    would run at once, inside the hook), so that it ends the run where the run can end,
    with its one line, and cuts a blocking call short as the first did. Anything else goes
    to Python's own hook.
    """
    if not (issubclass(unraisable.exc_type, (KeyboardInterrupt, _Terminated)) and _RECEIVED):
        sys.__unraisablehook__(unraisable)
        return
    import threading

    again = threading.Timer(0.01, signal.pthread_kill,
                            args=(threading.main_thread().ident, _RECEIVED[-1]))
    again.daemon = True
    try:
        again.start()
    except RuntimeError:  # the interpreter is shutting down: the run has ended anyway
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pmwm``; returns the exit code.

    0 on success (``pmwm nc``: 1 when the robot cannot run the program); 2 on bad input or
    failure (one line on stderr, nothing written); 130 on Ctrl-C and 143 on SIGTERM (one
    line; temporary files removed, servers stopped); 141, silently, when the reader of the
    output went away (``pmwm ... | head -1``). Run as the program (``argv`` None), a signal
    that comes once the work is done is ignored while the process exits; called with
    ``argv``, the caller's handlers are restored.
    """
    import threading

    program = argv is None  # pmwm itself, not a caller in Python
    argv = sys.argv[1:] if argv is None else list(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():  # before any heavy import
        previous = (signal.signal(signal.SIGTERM, _on_sigterm),
                    signal.signal(signal.SIGINT, _on_sigint), sys.unraisablehook)
        sys.unraisablehook = _on_unraisable
    _RECEIVED.clear()
    flags: dict[str, str] = {}
    try:
        return _run(argv, flags)
    except (BrokenPipeError, KeyboardInterrupt, _Terminated, PmwmError, OSError, MemoryError,
            ValueError) as exc:
        return _reported(exc, flags)
    finally:
        _restore(previous, program)


def _oserror_line(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"pmwm: error: {where}{exc.strerror or exc}"


#: What each kind of ending prints (one line on stderr, or nothing) and its exit code, in
#: the order they are tried: InvalidInput is named by the flag the user typed, where it came
#: from one; a ValueError is e.g. numpy rejecting a malformed rotation.
_ENDINGS = (
    (BrokenPipeError, 141, lambda exc, flags: None),
    (KeyboardInterrupt, 130, lambda exc, flags: "pmwm: interrupted"),
    (_Terminated, 143, lambda exc, flags: "pmwm: terminated"),
    (InvalidInput, 2, lambda exc, flags: "pmwm: error: " + _one_line(
        f"{flags.get(exc.argument, exc.argument)}: {exc.reason}")),
    (PmwmError, 2, lambda exc, flags: f"pmwm: error: {_one_line(exc)}"),
    (OSError, 2, lambda exc, flags: _oserror_line(exc)),
    (MemoryError, 2, lambda exc, flags: "pmwm: error: out of memory: use a coarser grid or "
     "fewer samples"),
    (ValueError, 2, lambda exc, flags: "pmwm: error: " + _one_line(InvalidInput("input",
                                                                               str(exc)))),
)


def _reported(exc: BaseException, flags: dict[str, str]) -> int:
    """The one line of how pmwm ended (stderr) and its exit code."""
    kind, code, line = next(e for e in _ENDINGS if isinstance(exc, e[0]))
    if kind is BrokenPipeError:
        _silence_stdout()
    if kind in (KeyboardInterrupt, _Terminated) and "distributed" in sys.modules:
        import logging  # a cluster cut short while it started closes at exit: its notes

        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # are noise now
    text = line(exc, flags)
    if text:
        print(text, file=sys.stderr)
    return code


def _restore(previous, program: bool) -> None:
    """The signal handlers after the run: ignored while pmwm itself exits, else restored."""
    if previous is not None and program:  # done: a signal now would cut the exit short
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    elif previous is not None:
        signal.signal(signal.SIGTERM, previous[0])
        signal.signal(signal.SIGINT, previous[1])
        sys.unraisablehook = previous[2]


def _run(argv: list[str], flags: dict[str, str]) -> int:
    """Parse and run; ``flags`` is filled with the flags given (for error messages)."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        flags.update(_given_flags(parser, args.command, argv))
        return args.func(args)
    except Exception as exc:  # a signal that a library turned into an error of its own
        stop = _signal_behind(exc)
        if stop is None:
            raise
        raise stop from None


def _signal_behind(exc: BaseException) -> BaseException | None:
    """The Ctrl-C or SIGTERM behind ``exc``, if one came during this run.

    A signal can arrive inside code that wraps what it catches: Python turns an exception
    in a class body's ``__set_name__`` (a dataclass being imported) into a RuntimeError,
    xacro turns anything into its own error, numpy's import reports a bad install. Both
    handlers record the signal first, so an error after one is the signal's.
    """
    if not _RECEIVED:
        return None
    return _Terminated() if _RECEIVED[0] == signal.SIGTERM else KeyboardInterrupt()


def _given_flags(parser: argparse.ArgumentParser, command: str,
                 argv: Sequence[str]) -> dict[str, str]:
    """Setting name -> flag, for the flags of ``command`` present in ``argv``."""
    out = {}
    for action in parser.commands[command].flags:
        for opt in action.option_strings:
            if any(tok == opt or tok.startswith(opt + "=") for tok in argv):
                out[action.dest] = opt
    return out


def _one_line(exc: BaseException | str) -> str:
    return " ".join(str(exc).split())


def _silence_stdout() -> None:
    """After a broken pipe: send what is still buffered for stdout nowhere (no second error)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or closed
        pass
