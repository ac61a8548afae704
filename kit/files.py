"""Reading the files users give, writing the kit's own atomically.

Reading: regular files only, never more than a cap.

A scenario or a session log named on the command line could be a FIFO (reading
it would wait forever), a device (``/dev/zero`` never ends, and its size is 0)
or a directory.  :func:`read_regular` opens without blocking, looks at what it
opened (``fstat``) before reading (:func:`open_regular`), and
:func:`read_regular` reads at most ``cap`` bytes.

Writing: :func:`atomic_write` writes a temporary file in the same folder, then
renames it over the target, so that a run killed half-way leaves the old file
or the new one (the run's outputs, the figures, a sweep's table).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from kit.errors import KitError

__all__ = ["PathLike", "atomic_write", "open_regular", "read_regular"]

#: A file name: text or an :class:`os.PathLike` (a :class:`pathlib.Path`).
PathLike = str | os.PathLike[str]


def open_regular(path: PathLike, what: str = "file") -> BinaryIO:
    """``path`` opened for reading in binary, once it is known to be a regular
    file (opened without blocking, then ``fstat``); its size is ``st_size``.

    Raises :class:`KitError` ``"PATH: what is wrong"`` for a missing or
    unreadable file, and for a FIFO, a device, a directory or a socket.
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise KitError(f"{path}: no such file") from None
    except OSError as err:
        raise KitError(f"{path}: cannot be read ({err.strerror or err})") from None
    except ValueError:  # a NUL byte in the name
        raise KitError(
            f"{str(path)!r}: is not a file name (it holds a NUL byte)"
        ) from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = _KINDS.get(stat.S_IFMT(mode), "a special file")
        raise KitError(
            f"{path}: is {kind}, not a regular file: a {what} must be a file"
        )
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_regular(
    path: PathLike, cap: int, what: str = "file", limit: str = ""
) -> bytes:
    """The bytes of the regular file ``path`` (:func:`open_regular`), refused
    when more than ``cap`` (``limit`` names the constant in the message).

    Examples
    --------
    >>> read_regular("/dev/zero", 10, "scenario file")
    Traceback (most recent call last):
    ...
    kit.errors.KitError: /dev/zero: is a character device, not a regular file: ...
    """
    with open_regular(path, what) as f:
        try:
            data = f.read(cap + 1)
        except OSError as err:
            raise KitError(f"{path}: cannot be read ({err.strerror or err})") from None
    if len(data) > cap:
        more = f" ({limit})" if limit else ""
        raise KitError(
            f"{path}: is more than {cap} bytes; a {what} is at most {cap} bytes{more}"
        )
    return data


_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def atomic_write(path: PathLike, write: Callable[[str], object]) -> Path:
    """Write a file atomically: ``write(tmp)`` then ``os.replace(tmp, path)``.

    A run killed half-way leaves either the old file or the new one, never a
    half-written one (the temporary file is removed on error).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = atomic_write(d / "a.txt", lambda tmp: pathlib.Path(tmp).write_text("hi"))
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('hi', ['a.txt'])
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: First characters that make a spreadsheet read a cell as a formula.
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def spreadsheet_text(text: str) -> str:
    """``text`` as a CSV cell that a spreadsheet shows as text: with a leading
    ``'`` (which a spreadsheet hides) when it starts as a formula would, or
    with ``'`` itself, so that :func:`from_spreadsheet_text` gives it back
    (a guard against CSV injection).

    >>> spreadsheet_text("=1+1"), spreadsheet_text("ann"), spreadsheet_text("'a")
    ("'=1+1", 'ann', "''a")
    """
    return "'" + text if text.startswith((*FORMULA_START, "'")) else text


def from_spreadsheet_text(cell: str) -> str:
    """The text :func:`spreadsheet_text` made ``cell`` from.

    >>> from_spreadsheet_text("'=1+1"), from_spreadsheet_text("''a")
    ('=1+1', "'a")
    """
    return cell[1:] if cell.startswith("'") else cell
