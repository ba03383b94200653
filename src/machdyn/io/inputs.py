"""Input files other than the model: only regular files, within a size limit, and for text
UTF-8, each refused with a message that names the option and the file.

A FIFO would block the read until a writer comes (for good if none does) and a device such
as ``/dev/urandom`` or ``/dev/zero`` never ends, so the kind of file is checked with
:func:`os.stat` before it is opened, and again on the open descriptor (opened without
blocking), so that a file swapped for a FIFO in between is refused too.
"""

from __future__ import annotations

import codecs
import os
import stat

from ..errors import MachdynError


class InputFileError(MachdynError):
    """An input file cannot be read: missing, not a regular file, too large, not text."""


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def check_file(path, what: str, max_bytes: int) -> int:
    """The size (bytes) of the regular file ``path``; :class:`InputFileError` naming
    ``what`` (the option, e.g. ``--process``) if it is missing, not a regular file or larger
    than ``max_bytes``. Nothing is opened."""
    name = os.fspath(path)
    if not str(name).strip():
        raise InputFileError(f"{what}: the file name is empty; give a file")
    try:
        st = os.stat(name)
    except FileNotFoundError:
        raise InputFileError(f"{what} {name}: no such file") from None
    except OSError as exc:
        raise InputFileError(f"{what} {name}: cannot read it: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(f"{what} {name} is {_kind(st.st_mode)}, not a regular file; "
                             "give a file")
    if st.st_size > max_bytes:
        raise InputFileError(f"{what} {name} has {st.st_size:,} bytes, more than the limit "
                             f"of {max_bytes:,} (docs/model-format.md, 'Limits')")
    return int(st.st_size)


def read_bytes(path, what: str, max_bytes: int) -> bytes:
    """The content of the regular file ``path`` (at most ``max_bytes``), checked as in
    :func:`check_file` before and after it is opened."""
    name = os.fspath(path)
    check_file(name, what, max_bytes)
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputFileError(f"{what} {name}: cannot read it: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as fh:
        mode = os.fstat(fh.fileno()).st_mode
        if not stat.S_ISREG(mode):
            raise InputFileError(f"{what} {name} is {_kind(mode)}, not a regular file; "
                                 "give a file")
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise InputFileError(f"{what} {name} has more than {max_bytes:,} bytes, the limit "
                             "(docs/model-format.md, 'Limits')")
    return data


def read_text(path, what: str, max_bytes: int) -> str:
    """The UTF-8 text (a byte-order mark is dropped) of the regular file ``path``; a file
    that is not UTF-8 is refused with the line of the first bad byte (and says so when it
    is UTF-16)."""
    name = os.fspath(path)
    raw = read_bytes(name, what, max_bytes)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        utf16 = raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
        raise InputFileError(
            f"{what} {name}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start})" + ("; it is UTF-16" if utf16 else "")
            + ": save it as UTF-8 text") from None
