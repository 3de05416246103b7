"""pmwm_pin replaces only what it made: atomic files, owned folders, stale temporaries."""

import json
import os
import subprocess
import sys

import pytest

from pmwm_pin import Design
from pmwm_pin.design.description import write_urdf
from pmwm_pin.exceptions import InvalidInput, OutputError
from pmwm_pin.support import files, folders


def listing(folder):
    return sorted(p.name for p in folder.iterdir())


# ---------------------------------------------------------------------------- single files
def test_an_atomic_write_that_fails_leaves_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "pmwm.urdf"
    write_urdf(Design.case("I"), target)
    before = target.read_text()

    def fail(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(OutputError, match="No space left") as err:
        write_urdf(Design.case("III"), target)
    assert str(target) in str(err.value) and ".tmp" not in str(err.value)
    assert target.read_text() == before
    assert listing(tmp_path) == ["pmwm.urdf"]


def test_a_missing_folder_is_named_not_a_temporary(tmp_path):
    with pytest.raises(OutputError, match="does not exist") as err:
        files.write_atomic(tmp_path / "no" / "x.urdf", "x")
    assert ".tmp" not in str(err.value) and "/no" in str(err.value)


def test_a_link_is_written_through_to_its_target(tmp_path):
    real = tmp_path / "real.urdf"
    real.write_text("old")
    os.chmod(real, 0o640)
    link = tmp_path / "link.urdf"
    link.symlink_to(real)
    files.write_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    assert os.stat(real).st_mode & 0o777 == 0o640  # the file's permissions are kept
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "created.txt")
    files.write_atomic(dangling, "x")
    assert dangling.is_symlink() and (tmp_path / "created.txt").read_text() == "x"


@pytest.mark.parametrize("kind", ["fifo", "folder", "device"])
def test_anything_but_a_regular_file_is_refused(tmp_path, kind):
    if kind == "fifo":
        target = tmp_path / "pipe"
        os.mkfifo(target)
    elif kind == "folder":
        target = tmp_path / "dir"
        target.mkdir()
    else:
        target = "/dev/null"
    before = os.stat(target)
    with pytest.raises(OutputError, match="refusing to replace it"):
        files.write_atomic(target, "data")
    after = os.stat(target)
    assert (after.st_ino, after.st_mode) == (before.st_ino, before.st_mode)
    if kind != "device":
        assert listing(tmp_path) == [os.path.basename(target)]


def test_figure_types_follow_the_extension(tmp_path):
    assert files.figure_format(tmp_path / "a.PDF") == "pdf"
    for bad in ("fig.jpg", "fig", "fig.png.txt"):
        with pytest.raises(InvalidInput, match="figure type"):
            files.figure_target(tmp_path / bad)


def test_figures_are_written_in_the_type_of_their_extension(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    heads = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}
    for ext, head in heads.items():
        fig = plt.figure()
        save_figure(fig, tmp_path / f"f.{ext}")
        assert (tmp_path / f"f.{ext}").read_bytes().startswith(head)


# ---------------------------------------------------------------------------- settings
@pytest.mark.parametrize(("text", "needle"), [
    ("5", "expected a table"), ("[1, 2]", "expected a table"), ("null: 1", "not a name"),
    ("1: x", "not a name"), ("a: {2: 3}", "not a name"), ("a: [", "not valid"),
])
def test_settings_files_must_be_tables_of_names(tmp_path, text, needle):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(InvalidInput, match=needle):
        files.read_settings(path)


# ---------------------------------------------------------------------------- owned folders
def test_output_folder_rules(tmp_path):
    assert folders.check_output_folder(tmp_path / "new", "study", replace=True)
    (tmp_path / "empty").mkdir()
    assert folders.check_output_folder(tmp_path / "empty", "study", replace=True)
    (tmp_path / "file").write_text("mine")
    with pytest.raises(OutputError, match="is not a folder"):
        folders.check_output_folder(tmp_path / "file", "study", replace=True)
    user = tmp_path / "user"
    user.mkdir()
    (user / "thesis.tex").write_text("mine")
    with pytest.raises(OutputError, match="did not make"):
        folders.check_output_folder(user, "study", replace=True)
    with pytest.raises(OutputError, match="did not make"):
        folders.check_output_folder(user, "optimize", replace=False)
    with pytest.raises(OutputError, match="does not exist"):
        folders.check_output_folder(tmp_path / "a" / "b", "study", replace=True)
    own = tmp_path / "own"
    own.mkdir()
    (own / "figures").mkdir()
    (own / "figures" / "f.png").write_text("made")
    folders.write_manifest(own, "study", ["figures/f.png"])
    assert folders.check_output_folder(own, "study", replace=True)
    (own / "figures" / "notes.txt").write_text("added by the user")
    with pytest.raises(OutputError, match="notes.txt"):
        folders.check_output_folder(own, "study", replace=True)
    with pytest.raises(OutputError, match="was made by pmwm study, not pmwm optimize"):
        folders.check_output_folder(own, "optimize", replace=False)  # another command's


def test_built_folder_swaps_in_and_replaces_only_its_own(tmp_path):
    out = tmp_path / "study"
    with folders.built_folder(out, "study") as tmp:
        (tmp / "report.md").write_text("one")
    assert listing(out) == [folders.MANIFEST, "report.md"]
    manifest = json.loads((out / folders.MANIFEST).read_text())
    assert manifest["entries"] == ["report.md"]
    with folders.built_folder(out, "study") as tmp:
        (tmp / "report.md").write_text("two")
    assert (out / "report.md").read_text() == "two" and listing(tmp_path) == ["study"]
    with pytest.raises(KeyboardInterrupt), folders.built_folder(out, "study") as tmp:
        (tmp / "report.md").write_text("three")
        raise KeyboardInterrupt
    assert (out / "report.md").read_text() == "two" and listing(tmp_path) == ["study"]


def test_the_working_directory_is_never_emptied(tmp_path, monkeypatch):
    (tmp_path / "keep.txt").write_text("mine")
    monkeypatch.chdir(tmp_path)
    for name in (".", "./", str(tmp_path), "..", "", " "):
        with pytest.raises(OutputError, match="working folder|empty folder name"), \
                folders.built_folder(name, "study"):
            pass
    assert listing(tmp_path) == ["keep.txt"]


def _killed_run(tmp_path):
    """A process that started a built folder beside tmp_path/study and was SIGKILLed."""
    code = ("import os, sys; from pmwm_pin.support import folders\n"
            "with folders.built_folder(sys.argv[1], 'study') as t:\n"
            "    (t / 'half.png').write_text('x'); os.kill(os.getpid(), 9)\n")
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "study")], check=False)


def test_stale_temporaries_of_killed_runs_are_removed(tmp_path):
    _killed_run(tmp_path)
    first = [p.name for p in tmp_path.iterdir() if p.name.startswith(".study.pmwm-")]
    _killed_run(tmp_path)  # removes the first's folder: they do not pile up
    second = [p.name for p in tmp_path.iterdir() if p.name.startswith(".study.pmwm-")]
    assert len(first) == len(second) == 1 and first != second
    foreign = tmp_path / ".study.pmwm-user"  # same name pattern, no marker: not ours
    foreign.mkdir()
    alive = tmp_path / ".study.pmwm-alive"  # a marker of a live process (this one)
    alive.mkdir()
    (alive / folders.TEMP_MARKER).write_text(json.dumps(
        {"pid": os.getpid(), "host": os.uname().nodename, "role": "new"}))
    with folders.built_folder(tmp_path / "study", "study") as tmp:
        (tmp / "report.md").write_text("done")
    assert listing(tmp_path) == [".study.pmwm-alive", ".study.pmwm-user", "study"]


def test_a_previous_output_moved_aside_by_a_killed_run_comes_back(tmp_path):
    aside = tmp_path / ".study.pmwm-old-1"
    aside.mkdir()
    (aside / "report.md").write_text("previous")
    folders.write_manifest(aside, "study", ["report.md"])
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (aside / folders.TEMP_MARKER).write_text(json.dumps(
        {"pid": int(dead), "host": os.uname().nodename, "role": "previous"}))
    folders.remove_stale(tmp_path / "study")
    assert listing(tmp_path) == ["study"]
    assert listing(tmp_path / "study") == [folders.MANIFEST, "report.md"]


@pytest.mark.parametrize("owner", ["study", "export", "nc", "optimize"])
def test_a_folder_is_refused_by_every_command_but_its_own(tmp_path, monkeypatch, capsys, owner):
    """The manifest names the command; another command exits 2 naming it, touching nothing."""
    from pmwm_pin.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text("x,y,z\n0,0,0\n1,0,0\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("made")
    folders.write_manifest(out, owner, ["report.md"])
    before = sorted((p.name, p.read_bytes()) for p in out.iterdir())
    argv = {"study": ["study", "--cases", "II"], "export": ["export"],
            "nc": ["nc", "p.csv"], "optimize": ["optimize", "--serial"]}
    for command, args in argv.items():
        if command == owner:
            continue
        assert main([*args, "--output", "out", "--quiet"] if command != "export"
                    else [*args, "--output", "out"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"pmwm: error: out: was made by pmwm {owner}, not pmwm {command}; "
                       "choose another --output"]
    assert sorted((p.name, p.read_bytes()) for p in out.iterdir()) == before


def test_a_search_never_overwrites_what_its_manifest_does_not_list(tmp_path, capsys):
    from pmwm_pin.cli import main

    out = tmp_path / "opt"
    out.mkdir()
    folders.write_manifest(out, "optimize", ["notes.txt"])  # a search's folder, nothing written
    for name in ("summary.json", "winner.urdf", "pareto.png", "results.jsonl", "study"):
        (out / name).write_text("the user's")
        assert main(["optimize", "--serial", "--quiet", "--output", str(out)]) == 2
        assert f"holds '{name}', which pmwm did not make" in capsys.readouterr().err
        assert (out / name).read_text() == "the user's"
        (out / name).unlink()
