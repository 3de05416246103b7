"""Output folders pmwm_pin owns: the manifest, the checks before work, building and swapping.

- An output folder (the study's, the design search's, ``pmwm nc``'s, a bundle) carries a
  manifest, :data:`MANIFEST`, with the command that made it and what it wrote there. An
  existing folder without one that is not empty, an existing file where a folder is
  expected, a folder of another command, or one holding entries its manifest does not
  list, is refused before any work starts: nothing is touched (:func:`check_output_folder`).
- A folder built beside its destination carries :data:`TEMP_MARKER` with the owner's process
  id; one left by a killed run (owner gone) is removed by the next run beside the same
  destination. Nothing without a marker is ever removed (:func:`built_folder`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import socket
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from pmwm_pin.exceptions import OutputError
from pmwm_pin.support.files import current_umask, write_atomic

MANIFEST = ".pmwm-manifest.json"  #: the list of entries pmwm_pin made in an output folder
TEMP_MARKER = ".pmwm-temp.json"  #: marks a folder being built: owner pid and host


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
    _check_entries(user, out, command, replace, writes)
    return out


def _check_entries(user: Path, out: Path, command: str, replace: bool,
                   writes: tuple[str, ...]) -> None:
    """An existing output folder: pmwm's, this command's, and holding nothing to be lost."""
    entries = _entries(out)
    manifest = read_manifest(out)
    if manifest is None:
        if entries:
            raise OutputError(user, f"is a folder that pmwm did not make (no {MANIFEST}) and "
                              "is not empty: choose another --output, or an empty folder")
        return
    if owner(manifest) != f"pmwm {command}":
        raise OutputError(user, f"was made by {owner(manifest)}, not pmwm {command}; "
                          "choose another --output")
    listed = _listed(manifest)
    foreign = sorted(entries - listed) if replace else []
    if foreign:
        raise OutputError(user, f"holds {foreign[0]!r}, which pmwm did not make; the "
                          f"{command} would replace this folder: move it first")
    foreign = sorted(name for name in writes if name in entries and name not in listed)
    if foreign:
        raise OutputError(user, f"holds {foreign[0]!r}, which pmwm did not make; the "
                          f"{command} would overwrite it: move it first")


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


def write_texts(path: str | os.PathLike, command: str, texts: dict[str, str],
                figures: Callable[[Path], object] | None = None) -> Path:
    """A folder of ``texts`` (file name -> text), and ``figures(folder / "figures")`` if given.

    Built beside and swapped in whole (:func:`built_folder`); returns ``path``.
    """
    with built_folder(path, command) as tmp:
        for name, text in texts.items():
            write_atomic(tmp / name, text)
        if figures is not None:
            (tmp / "figures").mkdir()
            figures(tmp / "figures")
    return Path(path)


def json_text(table: dict) -> str:
    """A table as the JSON pmwm writes: indented, strict (no NaN), a final newline."""
    return json.dumps(table, indent=2, allow_nan=False) + "\n"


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
