"""Reading files from users: only regular files, opened without blocking, and bounded JSON.

A path given by a user may name a FIFO (opening it for reading waits for a
writer that never comes), a device (``/dev/zero`` never ends) or a directory.
:func:`open_regular` opens with ``O_NONBLOCK`` (so the open itself cannot
wait), checks the *descriptor* it got with ``fstat`` (so a file swapped in
after a check cannot slip through) and refuses anything that is not a regular
file.  :func:`parse_json` refuses JSON nested deeper, or holding longer
integers, than a caller allows, before the parser could raise
``RecursionError`` or spend quadratic time converting digits.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

__all__ = [
    "JSONLimitError",
    "NotRegularFileError",
    "file_kind",
    "json_depth",
    "open_regular",
    "parse_json",
    "read_regular",
]

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


class NotRegularFileError(OSError):
    """A path that names a FIFO, a device, a socket or a directory where a regular file is needed."""


class JSONLimitError(ValueError):
    """JSON that nests deeper, or holds a longer integer, than the reader allows."""


def file_kind(mode: int) -> str:
    """What ``st_mode`` describes, as a message says it ("a FIFO (named pipe)", "a regular file", ...)."""
    for test, kind in _KINDS:
        if test(mode):
            return kind
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def open_regular(path: str | os.PathLike) -> BinaryIO:
    """``path`` opened for binary reading, if (after symbolic links) it is a regular file.

    The open cannot block: it uses ``O_NONBLOCK``, and the descriptor is then
    checked with ``fstat`` and read from directly.  Anything but a regular
    file raises :class:`NotRegularFileError` (an ``OSError`` whose
    ``strerror`` says what the path is); other failures raise the ``OSError``
    of the open (``FileNotFoundError``, ``PermissionError``, ...).

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> os.mkfifo(os.path.join(folder, "pipe"))
    >>> try:
    ...     open_regular(os.path.join(folder, "pipe"))
    ... except NotRegularFileError as exc:
    ...     print(exc.strerror)
    not a regular file: it is a FIFO (named pipe)
    """
    flags = (
        os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    )
    fd = os.open(path, flags)
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotRegularFileError(errno.EINVAL, f"not a regular file: it is {file_kind(mode)}", str(path))
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)  # a regular file never blocks; plain reads from here on
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


# a JSON string literal (escapes included), removed before brackets are counted
_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (brackets inside strings ignored)."""
    stripped = _STRING.sub("", text).encode("ascii", "ignore")
    codes = np.frombuffer(stripped, dtype=np.uint8)
    step = np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(step).max(initial=0))


def parse_json(
    text: str,
    *,
    max_depth: int = 64,
    max_int_digits: int = 1000,
    parse_constant: Callable[[str], Any] | None = None,
) -> Any:
    """``json.loads(text)`` refusing nesting deeper than ``max_depth`` and integers longer than ``max_int_digits``.

    Both limits raise :class:`JSONLimitError` (a ``ValueError``) saying which
    was passed; invalid JSON raises ``json.JSONDecodeError`` as ``json.loads``
    does.  The limits hold whatever ``sys.set_int_max_str_digits`` and the
    recursion limit are set to.

    >>> parse_json('{"a": [1, 2]}')
    {'a': [1, 2]}
    >>> parse_json("[" * 100 + "]" * 100)
    Traceback (most recent call last):
    ...
    island_aoa.files.JSONLimitError: nested 100 levels deep; at most 64 are allowed
    """
    depth = json_depth(text)
    if depth > max_depth:
        raise JSONLimitError(f"nested {depth} levels deep; at most {max_depth} are allowed")

    def parse_int(digits: str) -> int:
        if len(digits.lstrip("-")) > max_int_digits:
            raise JSONLimitError(
                f"an integer has {len(digits.lstrip('-'))} digits; at most {max_int_digits} are allowed"
            )
        return int(digits)

    kwargs: dict[str, Any] = {"parse_int": parse_int}
    if parse_constant is not None:
        kwargs["parse_constant"] = parse_constant
    return json.loads(text, **kwargs)


def read_regular(path: str | os.PathLike, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, refusing one larger than ``max_bytes`` (before and while reading).

    Raises what :func:`open_regular` raises, and ``ValueError`` for a file too
    large (its message gives the size and the limit).
    """
    with open_regular(path) as handle:
        size = os.fstat(handle.fileno()).st_size
        if size > max_bytes:
            raise ValueError(f"{Path(path)} is {size} bytes; at most {max_bytes} are read")
        data = handle.read(max_bytes + 1)
    if len(data) > max_bytes:  # grew while being read
        raise ValueError(f"{Path(path)} is larger than {max_bytes} bytes; at most {max_bytes} are read")
    return data
