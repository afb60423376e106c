"""Checkpoint files: a run's whole state as arrays plus a JSON header, never a pickle.

A checkpoint is an ``.npz`` archive (written atomically through
:mod:`island_aoa.atomic`, as ``np.savez`` writes it: one uncompressed
``.npy`` member per array).  It holds

- ``header``: UTF-8 JSON with the format name and version, the run's
  settings (to refuse resuming under other ones), the coordinator's state
  (iteration, status, its generator's ``bit_generator.state``) and each
  island generator's ``bit_generator.state``;
- the islands' arrays (``population``, ``fitness``, ``best_ever_x``, ``best_ever_f``,
  ``nfev``, and every array a strategy keeps in ``IslandStack.extra`` as
  ``extra.<name>``) and the run's ``history``.

The objective is not stored: it is bound again when the file is loaded.

A checkpoint file is untrusted input, read in two phases by
:func:`open_checkpoint`: first the JSON header alone (its size capped, its
nesting depth and integer lengths bounded), then, through
:meth:`CheckpointReader.arrays`, each array only after its declared ``.npy``
header (shape, dtype, order) and its zip entry's declared size agree with
what the caller expects and fit the caller's byte cap.  Members are inflated
here, never past their declared size, and checked against their CRC.  Only
regular files are opened, without blocking.  Nothing is ever unpickled.
Every way a file can be wrong raises one :class:`CheckpointError` naming it.
:func:`checkpoint_lock` keeps two runs from writing one checkpoint path.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import math
import os
import stat
import struct
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

import numpy as np

from .atomic import write_bytes
from .files import NotRegularFileError, file_kind, open_regular, parse_json
from .island import IslandStack

__all__ = [
    "FORMAT",
    "HEADER_MAX_BYTES",
    "VERSION",
    "CheckpointError",
    "CheckpointLockedError",
    "CheckpointReader",
    "checkpoint_lock",
    "open_checkpoint",
    "read_checkpoint",
    "stack_expected",
    "stack_from_arrays",
    "write_checkpoint",
]

FORMAT = "island_aoa.checkpoint"
#: 2: the settings are RunSettings' saved fields (pop_size, vectorized among them)
VERSION = 2

#: the most bytes the JSON header may hold (settings and generator states: a few kB per island)
HEADER_MAX_BYTES = 16 * 2**20
#: the deepest nesting the header may have (the writer's is 5)
HEADER_MAX_DEPTH = 32
#: the longest integer the header may hold (a 128-bit generator state has 39 digits)
HEADER_MAX_INT_DIGITS = 400
#: the most members an archive may list
MAX_MEMBERS = 4096
#: the longest ``.npy`` header read (numpy's own default limit)
NPY_HEADER_MAX_BYTES = 10_000
#: the dtype kinds an array may have: booleans and numbers
NUMERIC_KINDS = "biufc"

_CHUNK = 1 << 20
_LOCAL_HEADER = struct.Struct("<4sHHHHHLLLHH")  # the zip specification's local file header
_LOCAL_SIGNATURE = b"PK\x03\x04"
_NPY_MAGIC = b"\x93NUMPY"

#: an array's expectation: its shape (``None`` for an axis of any length) and its allowed dtype kinds
Expected = tuple[tuple[int | None, ...], str]

#: the bit generators a checkpoint may name (a plain dict: no name reaches getattr)
BIT_GENERATORS: dict[str, Any] = {
    "PCG64": np.random.PCG64,
    "PCG64DXSM": np.random.PCG64DXSM,
    "Philox": np.random.Philox,
    "SFC64": np.random.SFC64,
    "MT19937": np.random.MT19937,
}


class CheckpointError(ValueError):
    """A checkpoint file that cannot be read, or that belongs to another run."""


class CheckpointLockedError(CheckpointError):
    """Another run holds the checkpoint path (see :func:`checkpoint_lock`)."""


class _Malformed(Exception):
    """Raised inside the reader; turned into a CheckpointError naming the file."""


def write_checkpoint(path: str | os.PathLike, header: dict, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``header`` (after the format and version) and ``arrays`` to ``path`` atomically (an ``.npz`` archive)."""
    header = {"format": FORMAT, "version": VERSION, **header}
    payload = {"header": np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)}
    for name, value in arrays.items():
        value = np.asarray(value)
        if value.dtype.kind not in NUMERIC_KINDS or value.dtype.fields is not None:
            raise TypeError(
                f"checkpoint array {name!r} has dtype {value.dtype}; only numeric arrays are stored"
            )
        payload[name] = value
    buffer = io.BytesIO()
    savez: Any = np.savez
    savez(buffer, **payload)
    return write_bytes(path, buffer.getvalue())


# -- reading -------------------------------------------------------------------


class _MemberStream:
    """One zip member's bytes, inflated here: never more than its declared size, CRC checked at the end."""

    def __init__(self, handle: BinaryIO, info: zipfile.ZipInfo, file_size: int) -> None:
        handle.seek(info.header_offset)
        fixed = handle.read(_LOCAL_HEADER.size)
        if len(fixed) != _LOCAL_HEADER.size:
            raise _Malformed(f"the member {info.filename!r} is cut short (truncated file)")
        signature, _, flags, _, _, _, _, _, _, name_length, extra_length = _LOCAL_HEADER.unpack(fixed)
        if signature != _LOCAL_SIGNATURE:
            raise _Malformed(f"the member {info.filename!r} has no local header where the directory says")
        local_name = handle.read(name_length).decode("utf-8" if flags & 0x800 else "cp437", errors="replace")
        if local_name != info.orig_filename:
            raise _Malformed(f"the member {info.filename!r} has another name in its local header")
        self._start = info.header_offset + _LOCAL_HEADER.size + name_length + extra_length
        if self._start + info.compress_size > file_size:
            raise _Malformed(f"the member {info.filename!r} runs past the end of the file (truncated file)")
        if info.compress_type == zipfile.ZIP_STORED:
            if info.compress_size != info.file_size:
                raise _Malformed(f"the stored member {info.filename!r} declares two different sizes")
            self._inflater: Any = None
        elif info.compress_type == zipfile.ZIP_DEFLATED:
            self._inflater = zlib.decompressobj(-zlib.MAX_WBITS)
        else:
            raise _Malformed(
                f"the member {info.filename!r} uses compression method {info.compress_type}; "
                f"only stored and deflated members are read"
            )
        self._handle, self._info = handle, info
        self._raw_left, self._position = info.compress_size, self._start
        self._produced, self._crc = 0, 0

    def _raw(self, n: int) -> bytes:
        n = min(n, self._raw_left)
        if n <= 0:
            return b""
        self._handle.seek(self._position)
        data = self._handle.read(n)
        self._raw_left -= len(data)
        self._position += len(data)
        return data

    def read(self, n: int = -1) -> bytes:
        """Up to ``n`` more bytes of the member (all that is left, within its declared size, if ``n < 0``)."""
        declared = self._info.file_size
        want = declared - self._produced + 1 if n < 0 else n
        # one byte past the declared size is asked for, never more: enough to see an overrun
        want = min(want, declared - self._produced + 1)
        parts = []
        while want > 0:
            if self._inflater is None:
                data = self._raw(min(want, _CHUNK))
                if not data:
                    break
            else:
                if self._inflater.eof:
                    break
                data = self._inflater.unconsumed_tail or self._raw(_CHUNK)
                if not data:
                    break
                try:
                    data = self._inflater.decompress(data, want)
                except zlib.error as exc:
                    raise _Malformed(
                        f"the member {self._info.filename!r} is not valid deflate data ({exc})"
                    ) from None
            parts.append(data)
            want -= len(data)
            self._produced += len(data)
            self._crc = zlib.crc32(data, self._crc)
            if self._produced > declared:
                raise _Malformed(
                    f"the member {self._info.filename!r} inflates past its declared {declared} bytes"
                )
        return b"".join(parts)

    def readinto_array(self, nbytes: int) -> np.ndarray:
        """The next ``nbytes`` bytes as a uint8 array, filled chunk by chunk."""
        out = np.empty(nbytes, dtype=np.uint8)
        filled = 0
        while filled < nbytes:
            data = self.read(min(_CHUNK, nbytes - filled))
            if not data:
                raise _Malformed(f"the member {self._info.filename!r} ends early (truncated or corrupt)")
            out[filled : filled + len(data)] = np.frombuffer(data, dtype=np.uint8)
            filled += len(data)
        return out

    def finish(self) -> None:
        """Check the member ends at its declared size, whole, with its declared CRC."""
        if self.read(1):
            raise _Malformed(f"the member {self._info.filename!r} holds more than its declared size")
        name = self._info.filename
        if self._produced != self._info.file_size:
            raise _Malformed(f"the member {name!r} ends early (truncated or corrupt)")
        if self._inflater is not None and (
            not self._inflater.eof or self._inflater.unused_data or self._raw_left
        ):
            raise _Malformed(f"the member {name!r} is not a whole deflate stream")
        if self._inflater is None and self._raw_left:
            raise _Malformed(f"the member {name!r} ends early (truncated or corrupt)")
        if self._crc != self._info.CRC:
            raise _Malformed(f"the member {name!r} fails its CRC check (the file is corrupt)")


def _npy_header(stream: _MemberStream, name: str) -> tuple[tuple[int, ...], bool, np.dtype]:
    """The declared (shape, fortran order, dtype) of an ``.npy`` member, checked to be a numeric array."""
    try:
        major, minor = np.lib.format.read_magic(stream)
        if (major, minor) == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream, NPY_HEADER_MAX_BYTES)
        elif (major, minor) == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream, NPY_HEADER_MAX_BYTES)
        else:
            raise _Malformed(
                f"the member {name!r} is .npy version {major}.{minor}; versions 1.0 and 2.0 are read"
            )
    except _Malformed:
        raise
    except Exception as exc:  # numpy parses the (at most 10 kB) header with ast and tokenize: any failure
        raise _Malformed(
            f"the member {name!r} has no valid .npy header ({type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(fortran, bool) or not isinstance(shape, tuple):
        raise _Malformed(f"the member {name!r} has a malformed .npy header")
    if not isinstance(dtype, np.dtype) or dtype.kind not in NUMERIC_KINDS or dtype.fields is not None:
        raise _Malformed(f"the member {name!r} has dtype {dtype}; only numeric arrays are read")
    if dtype.subdtype is not None or dtype.itemsize == 0:
        raise _Malformed(f"the member {name!r} has dtype {dtype}; only numeric arrays are read")
    return shape, fortran, dtype


def _shape_text(shape: tuple[int | None, ...]) -> str:
    inner = ", ".join("any" if n is None else str(n) for n in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


class CheckpointReader:
    """An open checkpoint: its checked JSON ``header``; its arrays read on demand by :meth:`arrays`.

    Made by :func:`open_checkpoint`; a context manager (it holds the file open).

    Attributes
    ----------
    path : Path
        The file, as every error names it.
    header : dict
        The JSON header (format and version checked).
    names : tuple of str
        The array members the archive lists (the header excluded), sorted.
    """

    def __init__(self, path: Path, handle: BinaryIO) -> None:
        self.path = path
        self._handle = handle
        self._size = os.fstat(handle.fileno()).st_size
        self._members = self._directory()
        if "header" not in self._members:
            raise CheckpointError(f"{path} is not an island_aoa checkpoint: it has no header")
        self.names = tuple(sorted(n for n in self._members if n != "header"))
        self.header = self._read_header()

    def _fail(self, why: str) -> CheckpointError:
        return CheckpointError(f"{self.path} is not a readable island_aoa checkpoint: {why}")

    def _directory(self) -> dict[str, zipfile.ZipInfo]:
        handle = self._handle
        head = handle.read(len(_NPY_MAGIC))
        handle.seek(0)
        if head == _NPY_MAGIC:
            raise self._fail("it is a single .npy array, not an .npz archive")
        try:
            with zipfile.ZipFile(handle) as archive:
                infos = archive.infolist()
        except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError, struct.error) as exc:
            raise self._fail(f"not a zip archive ({type(exc).__name__}: {exc})") from None
        except (NotImplementedError, RuntimeError, TypeError, KeyError, IndexError, OverflowError) as exc:
            raise self._fail(f"its zip directory is corrupt ({type(exc).__name__}: {exc})") from None
        if len(infos) > MAX_MEMBERS:
            raise self._fail(f"it lists {len(infos)} members; a checkpoint has at most {MAX_MEMBERS}")
        members: dict[str, zipfile.ZipInfo] = {}
        for info in infos:
            if not info.filename.endswith(".npy"):
                raise self._fail(f"its member {info.filename!r} is not an .npy array (not an .npz archive)")
            name = info.filename[: -len(".npy")]
            if name in members:
                raise self._fail(f"it lists the member {info.filename!r} twice")
            if info.flag_bits & 0x1:
                raise self._fail(f"its member {info.filename!r} is encrypted")
            members[name] = info
        return members

    def _declare(
        self, name: str, expected: Expected
    ) -> tuple[_MemberStream, tuple[int, ...], bool, np.dtype]:
        """Open member ``name`` and check its declared npy header and sizes against ``expected``."""
        info = self._members[name]
        stream = _MemberStream(self._handle, info, self._size)
        shape, fortran, dtype = _npy_header(stream, name)
        want, kinds = expected
        if (
            len(shape) != len(want)
            or any(not isinstance(n, int) or n < 0 for n in shape)
            or any(w is not None and n != w for n, w in zip(shape, want, strict=True))
            or dtype.kind not in kinds
        ):
            raise _Malformed(
                f"the array {name!r} should have shape {_shape_text(want)} and dtype kind "
                f"{' or '.join(repr(k) for k in kinds)}; the file declares shape {shape}, dtype {dtype}"
            )
        nbytes = math.prod(shape) * dtype.itemsize
        if info.file_size != stream._produced + nbytes:
            raise _Malformed(
                f"the array {name!r} declares {nbytes} bytes of data; its zip entry declares "
                f"{info.file_size - stream._produced}"
            )
        return stream, shape, fortran, dtype

    def _read(self, name: str, declared: tuple[_MemberStream, tuple[int, ...], bool, np.dtype]) -> np.ndarray:
        stream, shape, fortran, dtype = declared
        nbytes = math.prod(shape) * dtype.itemsize
        data = stream.readinto_array(nbytes)
        stream.finish()
        return data.view(dtype).reshape(shape, order="F" if fortran else "C")

    def _read_header(self) -> dict:
        try:
            declared = self._declare("header", ((None,), "u"))
            if declared[3].itemsize != 1:
                raise _Malformed(f"the header has dtype {declared[3]}; it should be uint8")
            if declared[1][0] > HEADER_MAX_BYTES:
                raise _Malformed(
                    f"the header declares {declared[1][0]} bytes; at most {HEADER_MAX_BYTES} are read"
                )
            raw = self._read("header", declared).tobytes()
        except _Malformed as exc:
            raise self._fail(str(exc)) from None
        except OSError as exc:
            raise CheckpointError(
                f"{self.path}: cannot read the checkpoint ({exc.strerror or exc})"
            ) from None
        try:
            header = parse_json(
                raw.decode("utf-8"), max_depth=HEADER_MAX_DEPTH, max_int_digits=HEADER_MAX_INT_DIGITS
            )
        except UnicodeDecodeError as exc:
            raise CheckpointError(f"{self.path}: the checkpoint's header is not UTF-8 ({exc})") from None
        except ValueError as exc:  # JSONDecodeError, JSONLimitError
            raise CheckpointError(f"{self.path}: the checkpoint's header is not valid JSON ({exc})") from None
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise CheckpointError(f"{self.path} is not an island_aoa checkpoint (no {FORMAT!r} header)")
        if header.get("version") != VERSION:
            raise CheckpointError(
                f"{self.path} is a checkpoint of format version {header.get('version')!r}; this version reads {VERSION}"
            )
        return header

    def arrays(self, expected: Mapping[str, Expected], max_bytes: int) -> dict[str, np.ndarray]:
        """The archive's arrays, each checked against ``expected`` before any of its data is read.

        Parameters
        ----------
        expected : mapping of str to (shape, kinds)
            Every array the caller takes: its shape (a tuple of ints, ``None``
            for an axis of any length) and the dtype kinds it may have (a
            string such as ``"f"`` or ``"iu"``; only ``"biufc"`` are read).
            An array the archive lacks, or one it holds that is not expected,
            is a :class:`CheckpointError`.
        max_bytes : int
            The most bytes all the arrays together may declare: a small
            multiple of the state's size.  Checked on the declared headers,
            before anything is inflated.

        Returns
        -------
        dict of str to ndarray
            The arrays, as stored (their dtype within the allowed kinds).
        """
        unexpected = sorted(set(self.names) - set(expected))
        missing = sorted(set(expected) - set(self.names))
        if unexpected:
            raise CheckpointError(
                f"{self.path}: the checkpoint holds arrays this run does not use: {unexpected}"
            )
        if missing:
            raise CheckpointError(
                f"{self.path}: the checkpoint has no array {missing[0]!r} (missing: {missing})"
            )
        with self._reading():
            declared = {name: self._declare(name, expected[name]) for name in self.names}
            total = sum(math.prod(d[1]) * d[3].itemsize for d in declared.values())
            if total > max_bytes:
                raise _Malformed(
                    f"its arrays declare {total} bytes; this run's state takes at most {max_bytes}"
                )
            return {name: self._read(name, d) for name, d in declared.items()}

    @contextlib.contextmanager
    def _reading(self) -> Iterator[None]:
        """Turn what reading the members raises into one CheckpointError naming the file."""
        try:
            yield
        except _Malformed as exc:
            raise CheckpointError(f"{self.path}: {exc}") from None
        except OSError as exc:
            raise CheckpointError(
                f"{self.path}: cannot read the checkpoint ({exc.strerror or exc})"
            ) from None

    def _declared_as_they_are(self) -> dict[str, Expected]:
        """Each array member's own declaration as an expectation (its number of axes, any lengths)."""
        expected: dict[str, Expected] = {}
        with self._reading():
            for name in self.names:
                shape, _, _ = _npy_header(_MemberStream(self._handle, self._members[name], self._size), name)
                expected[name] = (tuple(None for _ in shape), NUMERIC_KINDS)
        return expected

    def close(self) -> None:
        """Close the file."""
        self._handle.close()

    def __enter__(self) -> CheckpointReader:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def open_checkpoint(path: str | os.PathLike) -> CheckpointReader:
    """The checkpoint at ``path`` opened, its header read and checked; the arrays wait for :meth:`~CheckpointReader.arrays`.

    Only a regular file is opened (a FIFO, a device or a directory is a
    :class:`CheckpointError` naming it; the open never blocks).  A missing file
    raises ``FileNotFoundError``.  Every malformed file raises
    :class:`CheckpointError` naming it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.ckpt"
    >>> _ = write_checkpoint(path, {"note": "hi"}, {"x": np.arange(3.0)})
    >>> with open_checkpoint(path) as reader:
    ...     reader.header["note"], reader.arrays({"x": ((3,), "f")}, max_bytes=1024)["x"]
    ('hi', array([0., 1., 2.]))
    """
    path = Path(path)
    try:
        handle = open_regular(path)
    except FileNotFoundError:
        raise
    except NotRegularFileError as exc:
        raise CheckpointError(f"{path} is not a readable island_aoa checkpoint: {exc.strerror}") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot read the checkpoint ({exc.strerror or exc})") from None
    try:
        return CheckpointReader(path, handle)
    except BaseException:
        handle.close()
        raise


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """The ``(header, arrays)`` of the checkpoint at ``path``, every member taken as it declares itself.

    For callers that cannot say beforehand which arrays they expect: each
    array must still be numeric with a consistent ``.npy`` header and zip
    entry, and all of them together may declare at most four times the
    file's size (``np.savez`` stores its members uncompressed).  A run that
    knows its state's shapes reads through :func:`open_checkpoint` instead.
    """
    with open_checkpoint(path) as reader:
        return reader.header, reader.arrays(
            reader._declared_as_they_are(), max_bytes=4 * reader._size + _CHUNK
        )


def stack_expected(
    shape: tuple[int, int, int], extra: Mapping[str, Expected] | None = None
) -> dict[str, Expected]:
    """What :meth:`CheckpointReader.arrays` should expect of an island stack of ``shape`` = (I, n, d).

    ``extra`` maps each strategy array (``IslandStack.extra``) to its
    expectation; their members are named ``extra.<name>``.
    """
    islands, n, d = shape
    expected: dict[str, Expected] = {
        "population": ((islands, n, d), "f"),
        "fitness": ((islands, n), "f"),
        "best_ever_x": ((islands, d), "f"),
        "best_ever_f": ((islands,), "f"),
        "nfev": ((islands,), "i"),
    }
    for name, want in (extra or {}).items():
        expected[f"extra.{name}"] = want
    return expected


# -- one run per checkpoint path -----------------------------------------------


@contextlib.contextmanager
def checkpoint_lock(path: str | os.PathLike) -> Iterator[Path]:
    """Hold ``<path>.lock`` (an exclusive ``fcntl.flock``) for the body: one run per checkpoint path.

    A second holder, in this process or another, fails at once with
    :class:`CheckpointLockedError` naming the path and the holder's pid.  The
    lock dies with its holder's process (the kernel releases it), so a killed
    run never leaves a path locked; the lock file is removed on a clean exit,
    while still locked (a run that opened the removed file sees that and
    locks the new one instead).  Processes forked inside the body share the
    lock until they exit.  Yields the lock file's path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.ckpt"
    >>> with checkpoint_lock(path):
    ...     try:
    ...         with checkpoint_lock(path):
    ...             pass
    ...     except CheckpointLockedError as exc:
    ...         print("in use by another run" in str(exc))
    True
    """
    path = Path(path)
    lock_path = path.with_name(path.name + ".lock")
    # never through a symbolic link: the lock file is truncated and written once locked
    flags = (
        os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    )
    while True:
        try:
            fd = os.open(lock_path, flags, 0o666)
        except OSError as exc:
            raise CheckpointError(
                f"{path}: cannot create the lock file {lock_path} ({exc.strerror or exc})"
            ) from None
        try:
            mode = os.fstat(fd).st_mode
            if not stat.S_ISREG(mode):
                raise CheckpointError(
                    f"{path}: the lock file {lock_path} is {file_kind(mode)}, not a regular file"
                )
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
                raise CheckpointLockedError(
                    f"{path} is in use by another run (process {holder} holds {lock_path}); "
                    f"wait for it to finish or use another checkpoint path"
                ) from None
            try:  # the file may have been removed by its last holder between our open and flock
                same = os.stat(lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield lock_path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)  # while locked: nobody else holds this file
        os.close(fd)


def generator_state(rng: np.random.Generator) -> dict:
    """A generator's ``bit_generator.state`` (JSON-compatible: names and integers)."""
    return _plain(rng.bit_generator.state)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return {"__array__": value.dtype.str, "values": value.tolist()}
    if isinstance(value, np.integer):
        return int(value)
    return value


def _unplain(value: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {"__array__", "values"}:
            return np.asarray(value["values"], dtype=np.dtype(value["__array__"]))
        return {k: _unplain(v) for k, v in value.items()}
    return value


def generator_from_state(state: Any, path: Path, what: str) -> np.random.Generator:
    """A Generator with ``bit_generator.state = state``; CheckpointError naming ``path`` if invalid."""
    if not isinstance(state, dict) or state.get("bit_generator") not in BIT_GENERATORS:
        raise CheckpointError(f"{path}: {what} has no known bit generator state")
    try:
        bit_generator = BIT_GENERATORS[state["bit_generator"]]()
        bit_generator.state = _unplain(state)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise CheckpointError(f"{path}: {what} is not a valid generator state ({exc})") from None
    return np.random.Generator(bit_generator)


def stack_arrays(stack: IslandStack) -> tuple[dict, dict[str, np.ndarray]]:
    """``(header part, arrays)`` of an island stack."""
    header = {
        "ids": list(stack.ids),
        "iteration": int(stack.iteration),
        "maxiter": int(stack.maxiter),
        "rngs": [generator_state(r) for r in stack.rngs],
        "extra": sorted(stack.extra),
    }
    arrays = {
        "population": stack.population,
        "fitness": stack.fitness,
        "best_ever_x": stack.best_ever_x,
        "best_ever_f": stack.best_ever_f,
        "nfev": np.asarray(stack.nfev, dtype=np.int64),
    }
    for name, value in stack.extra.items():
        arrays[f"extra.{name}"] = np.asarray(value)
    return header, arrays


def stack_from_arrays(
    header: Any, arrays: dict[str, np.ndarray], path: Path, shape: tuple[int, int, int], bounds: tuple
) -> IslandStack:
    """The island stack saved by :func:`stack_arrays`, every part checked against ``shape`` = (I, n, d)."""
    islands = shape[0]
    if not isinstance(header, dict):
        raise CheckpointError(f"{path}: the checkpoint holds no island state")
    for name, (want, kind) in stack_expected(shape).items():
        value = arrays.get(name)
        if value is None or value.shape != want or value.dtype.kind != kind:
            got = "missing" if value is None else f"shape {value.shape}, dtype {value.dtype}"
            raise CheckpointError(f"{path}: the array {name!r} should have shape {want}; it is {got}")
    ids, rngs, extra_names = header.get("ids"), header.get("rngs"), header.get("extra")
    if ids != list(range(islands)):
        raise CheckpointError(f"{path}: the islands saved are {ids!r}; expected 0 .. {islands - 1}")
    if not isinstance(rngs, list) or len(rngs) != islands:
        raise CheckpointError(f"{path}: expected {islands} island generator states")
    if not isinstance(extra_names, list) or not all(isinstance(k, str) for k in extra_names):
        raise CheckpointError(f"{path}: the list of strategy arrays ('extra') is malformed")
    extra = {}
    for name in extra_names:
        value = arrays.get(f"extra.{name}")
        if value is None or value.ndim == 0 or value.shape[0] != islands or value.dtype.kind not in "fiub":
            raise CheckpointError(f"{path}: the strategy array {name!r} is missing or malformed")
        extra[name] = value.copy()
    iteration, maxiter = header.get("iteration"), header.get("maxiter")
    if not (isinstance(iteration, int) and isinstance(maxiter, int) and 0 <= iteration <= maxiter):
        raise CheckpointError(f"{path}: the islands' iteration {iteration!r} is malformed")
    return IslandStack(
        ids=tuple(ids),
        population=arrays["population"].astype(float),
        fitness=arrays["fitness"].astype(float),
        best_ever_x=arrays["best_ever_x"].astype(float),
        best_ever_f=arrays["best_ever_f"].astype(float),
        nfev=arrays["nfev"].astype(np.int64),
        rngs=[generator_from_state(s, path, f"island {i}'s generator") for i, s in enumerate(rngs)],
        iteration=iteration,
        maxiter=maxiter,
        lower=bounds[0],
        upper=bounds[1],
        extra=extra,
    )


def state_checksum(header: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of a checkpoint's header (but its ``checksum``) and arrays: a file changed after writing fails it."""
    digest = hashlib.sha256()
    digest.update(json.dumps({k: v for k, v in header.items() if k != "checksum"}, sort_keys=True).encode())
    for name in sorted(arrays):
        value = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{value.dtype.str}:{value.shape}".encode())
        digest.update(value.tobytes())
    return digest.hexdigest()


def check_checksum(header: dict, arrays: dict[str, np.ndarray], path: Path) -> None:
    """CheckpointError naming ``path`` unless its checksum matches what it holds."""
    saved = header.get("checksum")
    if not isinstance(saved, str):
        raise CheckpointError(f"{path}: the checkpoint has no checksum")
    header_part = {k: v for k, v in header.items() if k not in ("format", "version")}
    if state_checksum(header_part, arrays) != saved:
        raise CheckpointError(
            f"{path} was changed after it was written (its checksum does not match what it holds); "
            "it cannot be resumed"
        )


def implausible_state(stack: IslandStack, history: np.ndarray, island_size: int) -> str:
    """Why ``stack`` and ``history`` cannot be a run's state ('' when they can): the invariants every step keeps."""
    lower, upper = stack.lower, stack.upper
    for name, x in (("population", stack.population), ("best_ever_x", stack.best_ever_x)):
        if not np.isfinite(x).all():
            return f"{name} holds a value that is not finite"
        if ((x < lower) | (x > upper)).any():
            return f"{name} holds a point outside the bounds"
    for name, f in (("fitness", stack.fitness), ("best_ever_f", stack.best_ever_f)):
        if np.isnan(f).any():
            return f"{name} holds NaN (NaN is stored as +inf)"
    if (stack.best_ever_f > stack.fitness.min(axis=1)).any():
        return "an island's best ever value is worse than one of its members"
    if (stack.nfev != island_size * (stack.iteration + 1)).any():
        return f"an island's evaluation count is not {island_size} x (iterations + 1)"
    if np.isnan(history).any() or (np.diff(history) > 0).any():
        return "the best-so-far history is not a non-increasing series of numbers"
    if history.size and history[-1] != stack.best_ever_f.min():
        return "the history's last value is not the best value the islands hold"
    for name, value in stack.extra.items():
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return f"the strategy array {name!r} holds a value that is not finite"
    return ""
