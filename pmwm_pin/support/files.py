"""Files pmwm_pin writes and reads, and the one rule they follow.

**The rule: pmwm_pin replaces only what it made itself.** A file is written atomically
(:func:`write_atomic`): a temporary file beside it, then a rename, so a reader sees the old
file or the new one, never half of one. A symbolic link is written through to its target; a
path that exists and is not a regular file (a folder, a FIFO, a device) is refused. Errors
name the user's path, never the temporary one. Input files are regular files of bounded
size (:func:`read_input`); names that become file names are checked
(:func:`file_name_part`) and kept inside their folder (:func:`inside`). Output folders
follow the same rule: :mod:`.folders`.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import stat
import tempfile
from pathlib import Path

from pmwm_pin.exceptions import InvalidInput, OutputError

FIGURE_FORMATS = ("png", "pdf", "svg")  #: figure file types, by extension


# ---------------------------------------------------------------------------- single files
def current_umask() -> int:
    """The process's file-creation mask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_target(path: str | os.PathLike, what: str = "output") -> Path:
    """The regular file that writing ``path`` would replace (links followed), checked.

    Call it before long work, so that a bad destination fails first.

    Raises:
        OutputError: the folder does not exist, or ``path`` exists and is not a regular file.
    """
    user = Path(path)
    if str(path) == "":
        raise OutputError(user, f"{what}: empty path")
    target = Path(os.path.realpath(user))
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(user, f"cannot write {what}: folder {user.parent} does not exist")
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as exc:
        raise OutputError(user, f"cannot write {what}: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
        raise OutputError(user, f"cannot write {what}: it is {kind}; refusing to replace it")
    return target


def write_atomic(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``.

    A link is written through to its target; an existing non-regular file is refused. On any
    error (or interruption) the temporary file is removed and an existing file is untouched.

    Raises:
        OutputError: naming ``path`` (see :func:`file_target`), or the system's reason.
    """
    target = file_target(path)
    payload = data.encode() if isinstance(data, str) else data
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise OutputError(Path(path), f"cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        try:  # keep the replaced file's permissions; mkstemp makes 0600
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~current_umask()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except OSError as exc:
        _remove_quietly(tmp)
        raise OutputError(Path(path), f"cannot write: {exc.strerror or exc}") from None
    except BaseException:
        _remove_quietly(tmp)
        raise
    return Path(path)


def _remove_quietly(path: str | os.PathLike) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


def figure_format(path: str | os.PathLike) -> str:
    """The figure file type of ``path`` by its extension (png, pdf, svg).

    Raises:
        InvalidInput: another extension, or none.
    """
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        raise InvalidInput(str(path), f"figure type {ext or '(no extension)'!r} is not one of "
                           f"{', '.join('.' + f for f in FIGURE_FORMATS)}")
    return ext


def figure_target(path: str | os.PathLike) -> Path:
    """Check a figure destination before the work: its type and :func:`file_target`."""
    figure_format(path)
    return file_target(path, "figure")


# ---------------------------------------------------------------------------- names
#: A name that becomes part of a file name (a design's, in a study): a letter or digit, then
#: letters, digits, ``_``, ``-`` or ``.``; at most 64 characters. No separator, no ``..``.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


def file_name_part(name: object, what: str) -> str:
    """``name`` when it can be part of a file name (:data:`NAME_PATTERN`), else an error.

    Raises:
        InvalidInput: naming ``what``, the name and the rule.
    """
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None or ".." in name:
        raise InvalidInput(what, f"{name!r} is not a usable name: 1-64 letters, digits, '_', "
                           "'-' or '.', starting with a letter or digit, no '..'")
    return name


def inside(folder: str | os.PathLike, *parts: str) -> Path:
    """``folder/parts...``, checked to stay inside ``folder`` once links are followed.

    Raises:
        OutputError: the path would leave ``folder``.
    """
    root = Path(os.path.realpath(folder))
    path = Path(folder).joinpath(*parts)
    real = Path(os.path.realpath(path))
    if real != root and root not in real.parents:
        raise OutputError(path, f"leaves the output folder {folder}; refusing to write it")
    return path


# ---------------------------------------------------------------------------- cache
def cache_dir() -> Path:
    """Folder for rendered files: ``$XDG_CACHE_HOME/pmwm_pin`` (``~/.cache/pmwm_pin``)."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    path = root / "pmwm_pin"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(path, f"cannot create the cache folder: {exc.strerror}") from None
    return path


def cached_file(folder: Path, stem: str, suffix: str, text: str) -> Path:
    """``folder/<stem>-<hash of text><suffix>``, written (atomically) unless already there.

    The name carries the content's hash, so a file cached by another version or for another
    design is never taken for this content.
    """
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = folder / f"{stem}-{digest}{suffix}"
    try:
        if path.read_text() == text:
            return path
    except (OSError, UnicodeDecodeError):
        pass
    return write_atomic(path, text)


# ---------------------------------------------------------------------------- inputs
MAX_INPUT = 64 * 2**20  #: the largest input file read [bytes] (a program, a table, a config)


def read_input(path: str | os.PathLike, what: str, limit: int = MAX_INPUT) -> bytes:
    """The bytes of an input file, a regular file of at most ``limit`` bytes.

    A FIFO or a device would block, a folder cannot be read: each is refused.

    Raises:
        InvalidInput: naming ``what`` and the path: missing, not a regular file, too large,
            or unreadable.
    """
    p = Path(path)
    try:
        info = os.stat(p)
        if not stat.S_ISREG(info.st_mode):
            raise InvalidInput(what, f"{p} is not a regular file")
        if info.st_size > limit:
            raise InvalidInput(what, f"{p} is {info.st_size:,} bytes, more than {limit:,}")
        return p.read_bytes()
    except OSError as exc:
        raise InvalidInput(what, f"cannot read {p}: {exc.strerror or exc}") from None


# ---------------------------------------------------------------------------- settings
def read_settings(path: str | os.PathLike, what: str = "config") -> dict:
    """A TOML (.toml) or YAML (.yaml, .yml) file of settings as a dict (keys are strings).

    Raises:
        InvalidInput: unreadable, unknown format, not valid, not a table, or a key that is
            not a string.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".toml", ".yaml", ".yml"):
        raise InvalidInput(what, f"{p}: expected a .toml, .yaml or .yml file")
    try:
        text = read_input(p, what).decode()
    except UnicodeDecodeError:
        raise InvalidInput(what, f"cannot read {p}: not UTF-8 text") from None
    try:
        if suffix == ".toml":
            try:
                import tomllib
            except ModuleNotFoundError:  # Python 3.10
                import tomli as tomllib
            data = tomllib.loads(text)
        else:
            import yaml

            data = yaml.safe_load(text)
            data = {} if data is None else data
    except Exception as exc:  # the parsers' own errors
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InvalidInput(what, f"{p} is not valid: {first}") from None
    if not isinstance(data, dict):
        raise InvalidInput(what, f"{p}: expected a table of settings, got "
                           f"{type(data).__name__}")
    check_keys(data, f"{what} {p.name}")
    return data


def check_keys(data: dict, where: str) -> None:
    """Every key of a (nested) settings table must be a string (YAML allows others)."""
    for key, value in data.items():
        if not isinstance(key, str):
            raise InvalidInput(where, f"key {key!r} is not a name")
        if isinstance(value, dict):
            check_keys(value, f"{where}: {key}")
