"""Files and folders pmwm_pin writes, and the one rule they follow.

**The rule: pmwm_pin replaces only what it made itself.**

- A file is written atomically (:func:`write_atomic`): a temporary file beside it, then a
  rename, so a reader sees the old file or the new one, never half of one. A symbolic link
  is written through to its target; a path that exists and is not a regular file (a folder,
  a FIFO, a device) is refused. Errors name the user's path, never the temporary one.
- An output folder (the study's, the design search's) carries a manifest,
  :data:`MANIFEST`, listing what pmwm_pin wrote there. An existing folder without one that
  is not empty, an existing file where a folder is expected, or a folder holding entries
  that its manifest does not list, is refused before any work starts: nothing is touched.
- A folder built beside its destination (the study's) carries :data:`TEMP_MARKER` with the
  owner's process id; one left by a killed run (owner gone) is removed by the next run
  beside the same destination. Nothing without a marker is ever removed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import socket
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .exceptions import InvalidInput, OutputError

MANIFEST = ".pmwm-manifest.json"  #: the list of entries pmwm_pin made in an output folder
TEMP_MARKER = ".pmwm-temp.json"  #: marks a folder being built: owner pid and host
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


# ---------------------------------------------------------------------------- owned folders
def read_manifest(folder: Path) -> dict | None:
    """The manifest of ``folder``, or None when it has none (or an unreadable one)."""
    try:
        data = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(data, dict) and isinstance(data.get("entries"), list)):
        return None
    return data


def _entries(folder: Path) -> set[str]:
    """Every file and folder below ``folder``, as relative POSIX paths (the manifest aside)."""
    out = set()
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        for name in dirs + files:
            out.add((rel / name).as_posix())
    out.discard(MANIFEST)
    return out


def _listed(manifest: dict) -> set[str]:
    """The entries a manifest covers, with every parent folder of each."""
    out = set()
    for entry in manifest["entries"]:
        parts = Path(str(entry)).parts
        out.update(Path(*parts[:k]).as_posix() for k in range(1, len(parts) + 1))
    return out


def _refuse_working_folder(path: str | os.PathLike, command: str) -> Path:
    """The resolved output folder; ``""``, ``.``, the working folder or one above it refused."""
    user = Path(path)
    if str(path).strip() == "":
        raise OutputError(repr(str(path)), f"the {command} output: empty folder name; give a "
                          "folder with --output")
    out = Path(os.path.realpath(user))
    here = Path(os.path.realpath(os.getcwd()))
    if out == here or out in here.parents:
        raise OutputError(user, f"is the working folder or one above it; the {command} output "
                          "needs a folder of its own: choose another --output")
    return out


def owner(manifest: dict) -> str:
    """The command that made a folder, from its manifest (``"pmwm study"``, ...)."""
    return str(manifest.get("made_by", "an unknown command"))


def check_output_folder(path: str | os.PathLike, command: str, *,
                        replace: bool, writes: tuple[str, ...] = ()) -> Path:
    """Check an output folder before any work; returns its resolved path.

    A missing folder is fine (its parent must exist). An existing one must be empty or carry
    a manifest written by the same ``command`` (another command's folder is refused, naming
    its owner); with ``replace`` (the whole folder will be swapped for a new one) every entry
    in it must be listed in the manifest, so that nothing the user put there is lost.
    Without ``replace``, each of ``writes`` (the entries the command will write) that exists
    must be listed in the manifest. ``""``, ``.``, the working folder and the folders above
    it are refused for every command.

    Raises:
        OutputError: naming the path and what is wrong.
    """
    user = Path(path)
    out = _refuse_working_folder(path, command)
    if not out.parent.is_dir():
        raise OutputError(user, f"cannot write the {command} output: folder {user.parent} "
                          "does not exist")
    if not out.exists():
        return out
    if not out.is_dir():
        raise OutputError(user, f"exists and is not a folder; the {command} output needs a "
                          "folder: choose another --output")
    entries = _entries(out)
    manifest = read_manifest(out)
    if manifest is None:
        if entries:
            raise OutputError(user, f"is a folder that pmwm did not make (no {MANIFEST}) and "
                              "is not empty: choose another --output, or an empty folder")
        return out
    if owner(manifest) != f"pmwm {command}":
        raise OutputError(user, f"was made by {owner(manifest)}, not pmwm {command}; "
                          "choose another --output")
    listed = _listed(manifest)
    if replace:
        foreign = sorted(entries - listed)
        if foreign:
            raise OutputError(user, f"holds {foreign[0]!r}, which pmwm did not make; the "
                              f"{command} would replace this folder: move it first")
    foreign = sorted(name for name in writes if name in entries and name not in listed)
    if foreign:
        raise OutputError(user, f"holds {foreign[0]!r}, which pmwm did not make; the "
                          f"{command} would overwrite it: move it first")
    return out


def write_manifest(folder: Path, command: str, entries: list[str] | set[str]) -> None:
    """Write ``folder``'s manifest: the entries (relative paths) that ``command`` made."""
    data = {"made_by": f"pmwm {command}", "entries": sorted(set(entries))}
    write_atomic(folder / MANIFEST, json.dumps(data, indent=1) + "\n")


def add_to_manifest(folder: Path, command: str, *entries: str) -> None:
    """Add entries to ``folder``'s manifest (created if missing)."""
    manifest = read_manifest(folder)
    known = set(manifest["entries"]) if manifest else set()
    write_manifest(folder, command, known | set(entries))


def _owner_alive(marker: dict) -> bool:
    """Whether the process that wrote a temporary folder's marker may still be running."""
    if marker.get("host") != socket.gethostname():
        return True  # another machine's: cannot tell, leave it
    pid = marker.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _temp_marker(folder: Path) -> dict | None:
    try:
        data = json.loads((folder / TEMP_MARKER).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def remove_stale(out: Path) -> list[Path]:
    """Remove the temporary folders of killed runs beside ``out``; returns what was removed.

    Only folders named ``.<out name>.pmwm-*`` that carry :data:`TEMP_MARKER` of a process
    that is gone. A previous output moved aside by a run killed in the middle of the swap
    (``out`` missing) is moved back instead.
    """
    removed = []
    prefix = f".{out.name}.pmwm-"
    with contextlib.suppress(FileNotFoundError):
        for entry in out.parent.iterdir():
            if not entry.name.startswith(prefix) or entry.is_symlink() or not entry.is_dir():
                continue
            marker = _temp_marker(entry)
            if marker is None or _owner_alive(marker):
                continue
            if marker.get("role") == "previous" and not out.exists():
                (entry / TEMP_MARKER).unlink()
                entry.rename(out)
                continue
            shutil.rmtree(entry)
            removed.append(entry)
    return removed


def _mark(folder: Path, role: str) -> None:
    data = {"pid": os.getpid(), "host": socket.gethostname(), "role": role}
    (folder / TEMP_MARKER).write_text(json.dumps(data))


@contextlib.contextmanager
def built_folder(path: str | os.PathLike, command: str) -> Iterator[Path]:
    """Build an output folder beside ``path`` and swap it in when the block completes.

    The block writes into the yielded temporary folder. On success the manifest of
    everything in it is written and it replaces ``path`` (whose old content pmwm made, as
    :func:`check_output_folder` verified). On error or interruption the temporary folder
    is removed and ``path`` is untouched.
    """
    out = check_output_folder(path, command, replace=True)
    remove_stale(out)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.pmwm-", dir=out.parent))
    except OSError as exc:
        raise OutputError(Path(path), f"cannot write the {command} output: "
                          f"{exc.strerror or exc}") from None
    try:
        _mark(tmp, "new")
        yield tmp
        (tmp / TEMP_MARKER).unlink()
        write_manifest(tmp, command, _entries(tmp))
        check_output_folder(path, command, replace=True)  # nothing foreign arrived meanwhile
        _swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _swap(new: Path, out: Path) -> None:
    """Put folder ``new`` at ``out``; the previous ``out`` (pmwm's own) is removed after."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.pmwm-old-{os.getpid()}")
        _mark(out, "previous")  # a run killed between the two renames gets it back
        try:
            out.rename(old)
        except BaseException:
            (out / TEMP_MARKER).unlink()
            raise
    try:
        new.rename(out)
    except BaseException:
        if old is not None:
            old.rename(out)
            (out / TEMP_MARKER).unlink()
        raise
    os.chmod(out, 0o777 & ~current_umask())  # mkdtemp makes 0700
    if old is not None:
        shutil.rmtree(old)
