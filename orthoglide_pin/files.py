"""Reading the user's text files, and output files and folders that never destroy what this run did not create.

The rules, in one place:

* a file is written to a private temporary name beside its target and moved into place
  only once complete; without ``force`` the move cannot replace anything (a hard link,
  which fails if the name appeared meanwhile);
* ``force`` replaces only a regular file; a symbolic link, a folder, a device, a pipe or
  a socket is refused by name, as is a name ending in a path separator;
* an output folder is reserved at the start (``os.mkdir`` of its final name, which is
  atomic: a second run on the same name is refused at once), filled in a private
  temporary folder, and renamed onto the reservation at the end, which fails rather than
  replacing anything that someone else put there meanwhile;
* ``force`` replaces only a folder this package wrote (recognised by its marker file,
  which lists the files written), and removes from the old folder only those files;
* every failure is one :class:`OutputError` naming the path; an interrupted write
  leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
from collections.abc import Iterator
from pathlib import Path

from .errors import OrthoglideError

#: File that marks a folder as written by this package; holds the list of its files.
FOLDER_MARKER = ".orthoglide-output.json"
_TMP_PREFIX = ".orthoglide-"  # short: a target name of 255 bytes still gets a temporary name


class OutputError(OrthoglideError):
    """An output file or folder cannot be written, or may not be replaced."""


def read_user_text(path: str | Path, error: type[OrthoglideError], what: str = "") -> str:
    """The text of a user's input file: UTF-8, a byte-order mark (Windows editors, Excel's CSV) accepted.

    Args:
        path: The file.
        error: The error class to raise (e.g. ``GeometryError``).
        what: Words naming the kind of file in the message (``"geometry file "``).

    Raises:
        error: one line naming the file: unreadable, or not UTF-8 (with the offending byte).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(f"cannot read {what}{path}: {exc.strerror}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file (byte {raw[exc.start]:#04x} at offset {exc.start})") from None


def _why(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "file name too long"
    return exc.strerror or str(exc)


def _kind(mode: int) -> str:
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISREG(mode):
        return "a file"
    return "not a regular file"


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {_why(exc)}") from None


def _parent(path: Path) -> Path:
    parent = path.parent if str(path.parent) else Path(".")
    try:
        if not parent.is_dir():
            raise OutputError(f"cannot write {path}: folder {parent} does not exist")
    except OSError as exc:  # e.g. a parent name that is too long
        raise OutputError(f"cannot write {path}: {_why(exc)}") from None
    return parent


def check_file_target(path: str | Path, force: bool = False) -> Path:
    """Check that a file may be written at ``path``; return it as a Path.

    Raises:
        OutputError: ``path`` ends with a separator (names a folder), exists and not
            ``force``, is anything but a regular file (symbolic link, folder, device,
            pipe, socket), or its folder does not exist.
    """
    text = os.fspath(path)
    if not text or text.endswith(os.sep) or (os.altsep and text.endswith(os.altsep)):
        raise OutputError(f"{text!r} names a folder; give a file name")
    path = Path(text)
    info = _lstat(path)
    if info is not None:
        if not stat.S_ISREG(info.st_mode):
            raise OutputError(f"refusing to replace {path}: it is {_kind(info.st_mode)}, not a regular file")
        if not force:
            raise OutputError(f"refusing to overwrite {path} (use --force)")
    _parent(path)
    return path


def write_text_atomically(path: str | Path, text: str, force: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file moved into place.

    Without ``force`` the move never replaces a file, even one created during the write.

    Raises:
        OutputError: see :func:`check_file_target`; or the write failed (nothing is
            left behind; an existing ``path`` is untouched).
    """
    return write_bytes_atomically(path, text.encode("utf-8"), force=force)


def write_bytes_atomically(path: str | Path, content: bytes, force: bool = False) -> Path:
    """Write ``content`` to ``path`` like :func:`write_text_atomically`."""
    import tempfile  # here, not at the top: reading a user's file (every command) needs none of it

    path = check_file_target(path, force)
    parent = _parent(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=_TMP_PREFIX, suffix=".tmp")
        with os.fdopen(fd, "wb") as handle:
            handle.write(content)
        if force:
            check_file_target(path, force=True)  # still a regular file (or absent)
            os.replace(tmp, path)
        else:
            _move_without_replacing(Path(tmp), path)
        tmp = None
    except FileExistsError:
        raise OutputError(f"refusing to overwrite {path}: it appeared during the write (use --force)") from None
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {_why(exc)}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return path


def _move_without_replacing(tmp: Path, path: Path) -> None:
    try:
        os.link(tmp, path)  # fails with FileExistsError if path exists: nothing is replaced
    except FileExistsError:
        raise
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK):
            raise
        # A file system without hard links: a check and a rename (a small race remains).
        if os.path.lexists(path):
            raise FileExistsError(errno.EEXIST, "exists") from None
        os.rename(tmp, path)
        return
    os.unlink(tmp)


# ---- folders ------------------------------------------------------------------
def is_package_folder(path: str | Path) -> bool:
    """True when ``path`` is a real folder holding this package's marker file."""
    path = Path(path)
    info = _lstat(path)
    if info is None or not stat.S_ISDIR(info.st_mode):
        return False
    marker = _lstat(path / FOLDER_MARKER)
    return marker is not None and stat.S_ISREG(marker.st_mode)


def _check_folder_target(out: Path, force: bool) -> bool:
    """Whether ``out`` exists (and may be replaced); raise if it may not."""
    info = _lstat(out)
    if info is None:
        return False
    if not force:
        raise OutputError(f"refusing to write into the existing {out} (use --force)")
    if not stat.S_ISDIR(info.st_mode):
        raise OutputError(f"refusing to replace {out}: it is {_kind(info.st_mode)}, not a folder this package wrote")
    if not is_package_folder(out):
        raise OutputError(
            f"refusing to replace {out}: not a folder written by orthoglide (no {FOLDER_MARKER}); remove it yourself or choose another name"
        )
    here = Path.cwd().resolve()
    target = out.resolve()
    if target == here or target in here.parents:
        raise OutputError(f"refusing to replace {out}: it is (or contains) the current folder")
    return True


@contextlib.contextmanager
def new_folder(out: str | Path, force: bool = False, kind: str = "report") -> Iterator[Path]:
    """Reserve the folder ``out``, yield a private folder to fill, then move it into place.

    Use as ``with new_folder(out, force) as tmp: write files into tmp``. On success the
    filled folder is ``out`` (with a marker file listing its files); on any error or
    interruption nothing of this run is left, and nothing else was touched.

    Raises:
        OutputError: ``out`` exists and not ``force``; ``out`` is not a folder this
            package wrote (with ``force``); ``out`` was created or filled by someone
            else during the run; or writing failed.
    """
    import shutil  # before anything is created: the clean-up below must not wait on an import

    out = Path(out)
    parent = _parent(out)
    existed = _check_folder_target(out, force)
    reserved = False
    if not existed:
        try:
            os.mkdir(out)  # atomic: the name is ours, or this fails
        except FileExistsError:
            raise OutputError(f"refusing to write into {out}: it appeared just now (another run?)") from None
        except OSError as exc:
            raise OutputError(f"cannot create {out}: {_why(exc)}") from None
        reserved = True
    try:
        tmp = _private_folder(parent, ".partial")
    except OSError as exc:
        if reserved:
            _remove_empty(out)
        raise OutputError(f"cannot write into {parent}: {_why(exc)}") from None
    try:
        yield tmp
        _write_marker(tmp, kind)
        if reserved:
            _rename_onto_reservation(tmp, out)
        else:
            _replace_package_folder(tmp, out, parent)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)  # ours alone: a fresh, private name
        if reserved:
            _remove_empty(out)
        if isinstance(exc, OSError) and not isinstance(exc, OrthoglideError):
            raise OutputError(f"cannot write {out}: {_why(exc)}") from None
        raise


def _private_folder(parent: Path, suffix: str) -> Path:
    """A new empty folder of a fresh random name (permissions from the umask, unlike mkdtemp)."""
    import secrets  # here: it imports hashlib, random and more, which reading a file needs not

    for _ in range(100):
        folder = parent / f"{_TMP_PREFIX}{secrets.token_hex(6)}{suffix}"
        try:
            os.mkdir(folder)
        except FileExistsError:
            continue
        return folder
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(parent))


def _write_marker(folder: Path, kind: str) -> None:
    import json

    files = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and not p.is_symlink())
    (folder / FOLDER_MARKER).write_text(json.dumps({"written_by": f"orthoglide {kind}", "files": files}, indent=1), encoding="utf-8")


def _rename_onto_reservation(tmp: Path, out: Path) -> None:
    try:
        os.rename(tmp, out)  # replaces only an empty folder: ours, untouched
    except OSError as exc:
        if exc.errno in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
            raise OutputError(f"{out} was filled or replaced by someone else during the run; left it as it is, nothing written") from None
        raise


def _replace_package_folder(tmp: Path, out: Path, parent: Path) -> None:
    _check_folder_target(out, force=True)  # still ours
    old = _private_folder(parent, ".old")
    os.rename(out, old)  # onto an empty folder of ours
    try:
        os.rename(tmp, out)
    except OSError:
        os.rename(old, out)  # put the old folder back
        raise
    left = remove_package_folder(old)
    if left:
        print(
            f"orthoglide: note: kept the previous {out} as {old}: it holds files orthoglide did not write ({', '.join(left[:3])}"
            f"{', ...' if len(left) > 3 else ''})",
            file=sys.stderr,
        )


def remove_package_folder(folder: Path) -> list[str]:
    """Remove the files a package folder's marker lists, then its empty folders.

    Returns:
        The relative names of what was left (files this package did not write); the
        folder itself stays when that list is not empty.
    """
    import json

    try:
        listed = json.loads((folder / FOLDER_MARKER).read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        listed = []
    for name in [*listed, FOLDER_MARKER]:
        target = folder / name
        if ".." in Path(name).parts:
            continue
        info = _lstat(target)
        if info is not None and stat.S_ISREG(info.st_mode):
            with contextlib.suppress(OSError):
                os.unlink(target)
    for sub in sorted((p for p in folder.rglob("*") if p.is_dir() and not p.is_symlink()), key=lambda p: -len(p.parts)):
        _remove_empty(sub)
    _remove_empty(folder)
    if not folder.exists():
        return []
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _remove_empty(folder: Path) -> None:
    with contextlib.suppress(OSError):
        os.rmdir(folder)  # fails, harmlessly, unless empty
