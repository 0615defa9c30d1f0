"""Output files and folders: nothing this run did not create is ever replaced or deleted.

Fault injection throughout: the races (a file or folder appearing, or being filled,
during a write) and the failing system calls are provoked by wrapping the very calls
:mod:`orthoglide_pin.files` makes, inside ``tmp_path``; nothing here touches a system path.
"""

from __future__ import annotations

import errno
import json
import os
import tempfile

import pytest

from orthoglide_pin import files
from orthoglide_pin.cli import main
from orthoglide_pin.files import FOLDER_MARKER, OutputError, new_folder, write_text_atomically


def names(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---- files ---------------------------------------------------------------------
def test_a_new_file_is_written_and_an_existing_one_kept_without_force(tmp_path):
    target = tmp_path / "a.csv"
    write_text_atomically(target, "one")
    assert target.read_text() == "one"
    with pytest.raises(OutputError, match="refusing to overwrite"):
        write_text_atomically(target, "two")
    assert target.read_text() == "one"
    write_text_atomically(target, "two", force=True)
    assert target.read_text() == "two"
    assert names(tmp_path) == ["a.csv"]


def test_force_never_replaces_a_symlink_a_folder_or_a_special_file(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("precious")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    folder = tmp_path / "folder"
    folder.mkdir()
    for target, kind in ((link, "symbolic link"), (fifo, "named pipe"), (folder, "a folder")):
        with pytest.raises(OutputError, match=kind) as info:
            write_text_atomically(target, "x", force=True)
        assert str(target) in str(info.value)
    assert link.is_symlink() and real.read_text() == "precious"
    assert fifo.is_fifo() and folder.is_dir() and list(folder.iterdir()) == []
    assert names(tmp_path) == ["folder", "link.csv", "pipe", "real.csv"]


def test_a_name_ending_in_a_separator_names_a_folder(tmp_path):
    with pytest.raises(OutputError, match="names a folder"):
        write_text_atomically(f"{tmp_path / 'newdir'}{os.sep}", "x")
    assert names(tmp_path) == []


def test_a_file_appearing_during_the_write_is_not_replaced(tmp_path, monkeypatch):
    target = tmp_path / "r.csv"
    real_mkstemp = tempfile.mkstemp

    def racing_mkstemp(*args, **kwargs):  # another process creates the file meanwhile
        target.write_text("theirs")
        return real_mkstemp(*args, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", racing_mkstemp)
    with pytest.raises(OutputError, match="appeared during the write"):
        write_text_atomically(target, "ours")
    assert target.read_text() == "theirs"
    assert names(tmp_path) == ["r.csv"]


@pytest.mark.parametrize("failing", ["mkstemp", "link", "replace"])
def test_a_failing_write_is_one_error_and_leaves_nothing(tmp_path, monkeypatch, failing):
    target = tmp_path / "r.csv"
    force = failing == "replace"
    if force:
        target.write_text("old")

    def fail(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    def fail_unlink(*args, **kwargs):  # the cleanup fails too: still one clean error
        raise PermissionError(errno.EACCES, "Permission denied")

    if failing == "mkstemp":
        monkeypatch.setattr(tempfile, "mkstemp", fail)
    else:
        monkeypatch.setattr(files.os, failing, fail)
    with pytest.raises(OutputError, match=r"cannot write .*r\.csv: Permission denied"):
        write_text_atomically(target, "new", force=force)
    monkeypatch.undo()
    assert names(tmp_path) == (["r.csv"] if force else [])
    if force:
        assert target.read_text() == "old"
    monkeypatch.setattr(files.os, "link", fail)
    monkeypatch.setattr(files.os, "unlink", fail_unlink)
    with pytest.raises(OutputError, match="Permission denied"):
        write_text_atomically(tmp_path / "s.csv", "new")


def test_a_name_too_long_is_one_error(tmp_path):
    with pytest.raises(OutputError, match="too long"):
        write_text_atomically(tmp_path / ("n" * 300), "x")
    write_text_atomically(tmp_path / ("n" * 255), "x")  # the longest name still works
    assert names(tmp_path) == ["n" * 255]


def test_missing_folder_is_named(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        write_text_atomically(tmp_path / "no" / "r.csv", "x")


# ---- folders -------------------------------------------------------------------
def test_a_folder_is_reserved_at_the_start_and_filled_at_the_end(tmp_path):
    out = tmp_path / "rep"
    with new_folder(out) as work:
        assert out.is_dir() and list(out.iterdir()) == []  # reserved, still empty
        (work / "a.txt").write_text("a")
        (work / "sub").mkdir()
        (work / "sub" / "b.txt").write_text("b")
        with pytest.raises(OutputError, match="refusing"):  # a concurrent run is refused at once
            with new_folder(out):
                pass
    assert names(out) == [FOLDER_MARKER, "a.txt", "sub"]
    assert json.loads((out / FOLDER_MARKER).read_text())["files"] == ["a.txt", "sub/b.txt"]
    assert names(tmp_path) == ["rep"]


def test_a_folder_filled_by_someone_else_during_the_run_is_kept(tmp_path):
    out = tmp_path / "rep"
    with pytest.raises(OutputError, match="someone else"):
        with new_folder(out) as work:
            (work / "report.md").write_text("ours")
            (out / "precious.txt").write_text("precious")
    assert names(out) == ["precious.txt"] and (out / "precious.txt").read_text() == "precious"
    assert names(tmp_path) == ["rep"]


def test_a_folder_replaced_by_a_file_during_the_run_is_kept(tmp_path):
    out = tmp_path / "rep"
    with pytest.raises(OutputError, match="someone else"):
        with new_folder(out):
            out.rmdir()
            out.write_text("precious")
    assert out.read_text() == "precious"
    assert names(tmp_path) == ["rep"]


def test_an_interruption_leaves_nothing_and_keeps_an_older_folder(tmp_path):
    out = tmp_path / "rep"
    with pytest.raises(KeyboardInterrupt):
        with new_folder(out) as work:
            (work / "half.png").write_text("x")
            raise KeyboardInterrupt
    assert names(tmp_path) == []
    with new_folder(out) as work:
        (work / "report.md").write_text("older")
    with pytest.raises(KeyboardInterrupt):
        with new_folder(out, force=True) as work:
            (work / "report.md").write_text("newer")
            raise KeyboardInterrupt
    assert names(tmp_path) == ["rep"] and (out / "report.md").read_text() == "older"


def test_force_replaces_only_a_folder_this_package_wrote(tmp_path, monkeypatch):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "report.md").write_text("theirs")
    afile = tmp_path / "afile"
    afile.write_text("theirs")
    for target, reason in ((foreign, "not a folder written by orthoglide"), (afile, "it is a file, not a folder")):
        with pytest.raises(OutputError, match=reason):
            with new_folder(target, force=True):
                pass
    assert (foreign / "report.md").read_text() == "theirs" and afile.read_text() == "theirs"
    # the current folder, even a report folder, is never replaced
    ours = tmp_path / "ours"
    with new_folder(ours) as work:
        (work / "report.md").write_text("v1")
    monkeypatch.chdir(ours)
    with pytest.raises(OutputError, match="current folder"):
        with new_folder(".", force=True):
            pass
    monkeypatch.chdir(tmp_path)
    with new_folder(ours, force=True) as work:
        (work / "report.md").write_text("v2")
    assert (ours / "report.md").read_text() == "v2"
    assert names(tmp_path) == ["afile", "foreign", "ours"]


def test_force_keeps_files_it_did_not_write(tmp_path, capsys):
    out = tmp_path / "rep"
    with new_folder(out) as work:
        (work / "report.md").write_text("v1")
    with new_folder(out, force=True) as work:
        (out / "precious.txt").write_text("added during the run")
        (work / "report.md").write_text("v2")
    assert names(out) == [FOLDER_MARKER, "report.md"] and (out / "report.md").read_text() == "v2"
    kept = [p for p in tmp_path.iterdir() if p.name != "rep"]
    assert len(kept) == 1 and names(kept[0]) == ["precious.txt"]
    assert (kept[0] / "precious.txt").read_text() == "added during the run"
    assert "kept the previous" in capsys.readouterr().err


# ---- the commands ----------------------------------------------------------------
def test_report_keeps_a_folder_that_appears_during_the_run(tmp_path, monkeypatch, capsys):
    """Issue 11 item 1: `report --out X` while someone creates X/precious.txt."""
    from orthoglide_pin.report import plots

    out = tmp_path / "X"
    real = plots.monte_carlo_histograms

    def meanwhile(*args, **kwargs):
        (out / "precious.txt").write_text("precious")
        return real(*args, **kwargs)

    monkeypatch.setattr(plots, "monte_carlo_histograms", meanwhile)
    assert main(["report", "--quick", "--out", str(out)]) == 1
    errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("[")]  # not progress
    assert len(errors) == 1 and errors[0].startswith("orthoglide: error:") and "someone else" in errors[0]
    assert names(out) == ["precious.txt"]
    assert names(tmp_path) == ["X"]


@pytest.mark.parametrize("command", [["simulate"], ["view", "--posture", "Zero"]])
def test_commands_refuse_to_replace_a_symlink_with_force(tmp_path, capsys, command):
    real = tmp_path / "real"
    real.write_text("precious")
    link = tmp_path / "link"
    link.symlink_to(real)
    option = "--out" if command[0] == "simulate" else "--html"
    assert main([*command, option, str(link), "--force"]) == 1
    assert "symbolic link" in capsys.readouterr().err
    assert link.is_symlink() and real.read_text() == "precious"


def test_simulate_out_with_a_trailing_separator_writes_nothing(tmp_path, capsys):
    assert main(["simulate", "--out", f"{tmp_path / 'newdir'}{os.sep}"]) == 1
    assert "names a folder" in capsys.readouterr().err
    assert names(tmp_path) == []


def test_urdf_force_refuses_a_symlink_before_writing_either_file(tmp_path, capsys):
    real = tmp_path / "real"
    real.write_text("precious")
    (tmp_path / "orthoglide.yaml").symlink_to(real)
    assert main(["urdf", "--out", str(tmp_path), "--force"]) == 1
    assert "symbolic link" in capsys.readouterr().err
    assert names(tmp_path) == ["orthoglide.yaml", "real"] and real.read_text() == "precious"
