"""An output folder written as one set: every file of one run, nothing from another.

:func:`write_folder` builds the files in a new hidden sibling folder, then swaps it into
place: the old folder is renamed away, the new one renamed in, and the old one removed. A
reader therefore sees the old set or the new set, never a mixture and never a part (except
for the instant between the two renames, when the folder is absent; a crash in that instant
leaves the old set next to it as ``.NAME.old-*``).

A folder machdyn writes holds a manifest, :data:`MANIFEST`, that lists its files. Only such
a folder (or an empty one) is ever replaced: a folder with any other file in it is refused,
so that a mistyped ``--out ~`` cannot delete anything.
"""

from __future__ import annotations

import os
import secrets
import shutil
import tempfile
from pathlib import Path

from .atomic import OutputError, os_reason

#: The manifest file of a machdyn output folder: a header line, then one file name a line.
MANIFEST = ".machdyn-output"
_HEADER = "machdyn output folder"
#: A manifest larger than this (bytes) is not machdyn's.
_MANIFEST_MAX = 1_000_000


def _target(path: str | os.PathLike) -> Path:
    if not str(path).strip():
        raise OutputError("the folder name is empty")
    return Path(os.path.abspath(path))


def written_files(folder: Path) -> set[str] | None:
    """The file names a machdyn manifest in ``folder`` lists, or None if it has none."""
    try:
        with open(folder / MANIFEST, "rb") as fh:
            raw = fh.read(_MANIFEST_MAX + 1)
        lines = raw.decode("utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if len(raw) > _MANIFEST_MAX or not lines or not lines[0].startswith(_HEADER):
        return None
    return {n for n in lines[1:] if n}


def check_folder(path: str | os.PathLike) -> Path:
    """Raise OutputError unless :func:`write_folder` may write ``path``: it does not exist,
    or it is an empty folder, or a folder a machdyn run wrote (its manifest lists every
    file in it). Returns the absolute path."""
    target = _target(path)
    shown = str(path)
    if target.parent == target:
        raise OutputError(f"{shown!r} is the root of the file system")
    cwd = Path.cwd()
    if target == cwd or target in cwd.parents:
        raise OutputError(f"{shown!r} is or contains the current folder; machdyn replaces an "
                          "output folder as a whole, so give a folder of its own")
    if target.is_symlink():
        raise OutputError(f"{shown!r} is a symbolic link; give the folder itself")
    if not target.exists():
        return target
    if not target.is_dir():
        raise OutputError(f"{shown!r} exists and is not a folder")
    try:
        entries = set(os.listdir(target))
    except OSError as exc:
        raise OutputError(f"cannot read the folder {shown!r}: {os_reason(exc)}") from None
    if not entries:
        return target
    written = written_files(target)
    if written is None:
        raise OutputError(
            f"the folder {shown!r} exists and was not written by machdyn (it has no "
            f"{MANIFEST} file); machdyn replaces its output folder as a whole, so it leaves "
            "this one alone: give a new folder, or empty this one")
    foreign = sorted(entries - written - {MANIFEST})
    if foreign:
        more = f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
        raise OutputError(
            f"the folder {shown!r} holds {', '.join(map(repr, foreign[:5]))}{more}, which "
            "machdyn did not write; machdyn replaces its output folder as a whole, so it "
            "leaves this one alone: move those files, or give another folder")
    return target


def _write_file(path: Path, data: bytes) -> None:
    """One new file, flushed to the disk."""
    with open(path, "xb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _check_names(files: dict[str, bytes]) -> None:
    for name in files:
        if (not name or name in (".", "..", MANIFEST) or "/" in name or "\\" in name
                or "\0" in name):
            raise ValueError(f"write_folder: {name!r} is not a plain file name")


def _swap(new: Path, target: Path) -> None:
    """Put folder ``new`` where ``target`` is; the old ``target`` is removed."""
    if not os.path.lexists(target):
        os.rename(new, target)
        return
    old = target.with_name(f".{target.name}.old-{secrets.token_hex(4)}")
    os.rename(target, old)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(old, target)  # put the old set back
        raise
    shutil.rmtree(old, ignore_errors=True)


def write_folder(path: str | os.PathLike, files: dict[str, bytes]) -> list[str]:
    """Make the folder ``path`` hold exactly ``files`` (name -> content) and a manifest.

    The folder is built next to ``path`` and swapped in, so it is always one run's complete
    set. An existing ``path`` must be a machdyn output folder or empty (:func:`check_folder`).
    Raises OutputError with the path and the system's reason (permission, disk full, ...);
    then the temporary folder is removed and an existing ``path`` is unchanged. Returns the
    names written, in the order given.
    """
    _check_names(files)
    target = check_folder(path)
    shown = str(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder {str(target.parent)!r}: "
                          f"{os_reason(exc)}") from None
    tmp: Path | None = None
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.new-", dir=target.parent))
        for name, data in files.items():
            _write_file(tmp / name, data)
        _write_file(tmp / MANIFEST, "\n".join([
            f"{_HEADER}: written as one set by machdyn, which replaces the whole folder on "
            "its next run into it. Files:", *files]).encode("utf-8") + b"\n")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # as an ordinary new folder, not mkdtemp's 0700
        check_folder(path)  # still ours to replace
        _swap(tmp, target)
        tmp = None
    except OSError as exc:
        raise OutputError(f"cannot write the folder {shown!r}: {os_reason(exc)}") from None
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return list(files)
