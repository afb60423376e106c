"""Checkpoint files as untrusted input: only regular files, a bounded two-phase reader, stale temporaries, a lock."""

import json
import os
import signal
import struct
import subprocess
import sys
import textwrap
import threading
import time
import zipfile
import zlib

import numpy as np
import pytest

from island_aoa import CheckpointError, IslandOptimizer, minimize
from island_aoa.atomic import atomic_path, write_bytes
from island_aoa.checkpoint import (
    HEADER_MAX_BYTES,
    VERSION,
    CheckpointLockedError,
    checkpoint_lock,
    open_checkpoint,
    read_checkpoint,
    write_checkpoint,
)

BOUNDS = [(-5.0, 5.0)] * 3
GOOD_HEADER = {"format": "island_aoa.checkpoint", "version": VERSION}


def sphere(x):
    return float(np.sum(x**2))


# -- hand-made archives ----------------------------------------------------------


def npy_header(shape, descr="<f8", fortran=False):
    """The bytes of a version 1.0 .npy header declaring ``shape`` (no data)."""
    text = f"{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {tuple(shape)!r}, }}"
    text += " " * ((64 - (len(text) + 11) % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode("latin1")


def raw_zip(path, members):
    """A zip written byte by byte: ``members`` are (name, method, data as stored, declared size, crc)."""
    local, central, offset = [], [], 0
    for name, method, data, size, crc in members:
        encoded = name.encode()
        head = struct.pack(
            "<4sHHHHHLLLHH", b"PK\x03\x04", 20, 0, method, 0, 0x21, crc, len(data), size, len(encoded), 0
        )
        local.append(head + encoded + data)
        central.append(
            struct.pack(
                "<4s4B4HL2L5H2L",
                b"PK\x01\x02",
                20,
                3,
                20,
                0,
                0,
                method,
                0,
                0x21,
                crc,
                len(data),
                size,
                len(encoded),
                0,
                0,
                0,
                0,
                0o644 << 16,
                offset,
            )
            + encoded
        )
        offset += len(local[-1])
    directory = b"".join(central)
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, len(members), len(members), len(directory), offset, 0)
    path.write_bytes(b"".join(local) + directory + end)


def header_member(obj_or_bytes):
    raw = obj_or_bytes if isinstance(obj_or_bytes, bytes) else json.dumps(obj_or_bytes).encode()
    data = npy_header((len(raw),), "|u1") + raw
    return ("header.npy", zipfile.ZIP_STORED, data, len(data), zlib.crc32(data))


def deflated_zeros(prefix, total):
    """A raw deflate stream of ``prefix`` then zeros up to ``total`` bytes, built in a fraction of a second."""
    block = 1 << 24
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    first = compressor.compress(prefix + bytes(block - len(prefix))) + compressor.flush(zlib.Z_FULL_FLUSH)
    repeat = compressor.compress(bytes(block)) + compressor.flush(
        zlib.Z_FULL_FLUSH
    )  # the same for every block
    assert total % block == 0
    return first + repeat * (total // block - 1) + zlib.compressobj(9, zlib.DEFLATED, -15).flush()


def small_checkpoint(path, method="pso"):
    with IslandOptimizer(sphere, BOUNDS, method=method, maxiter=6, islands=2, pop_size=8, seed=4) as opt:
        next(opt)
        opt.save(path)
    return path


def expected_of(path):
    """The expectation a caller that knows the run would pass: the exact shapes and kinds saved."""
    with np.load(path, allow_pickle=False) as archive:
        out = {
            name: (archive[name].shape, archive[name].dtype.kind)
            for name in archive.files
            if name != "header"
        }
    return out


# -- only regular files, never blocking ---------------------------------------------


def call_with_deadline(function, seconds, release):
    """``function()``'s outcome (value or exception); if it is still running after ``seconds``, ``release()`` it and fail."""
    outcome = {}

    def run():
        try:
            outcome["value"] = function()
        except BaseException as exc:
            outcome["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        release()
        thread.join(5)
        pytest.fail(f"still blocked after {seconds} s")
    return outcome


def test_a_fifo_is_refused_at_once_and_never_blocks(tmp_path):
    fifo = tmp_path / "run.ckpt"
    os.mkfifo(fifo)

    def release():  # a writer unblocks a reader stuck in open()
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)

    for attempt in (
        lambda: open_checkpoint(fifo),
        lambda: read_checkpoint(fifo),
        lambda: minimize(sphere, BOUNDS, maxiter=3, seed=0, checkpoint=fifo),
    ):
        outcome = call_with_deadline(attempt, 10, release)
        error = outcome.get("error")
        assert isinstance(error, CheckpointError), outcome
        assert str(fifo) in str(error) and "FIFO" in str(error)


@pytest.mark.parametrize("target", ["directory", "/dev/null", "/dev/zero"])
def test_a_directory_or_a_device_is_a_checkpoint_error_naming_it(tmp_path, target):
    path = tmp_path if target == "directory" else target
    with pytest.raises(
        CheckpointError, match=rf"{path}.*not a regular file: it is a (directory|character device)"
    ):
        open_checkpoint(path)


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        open_checkpoint(tmp_path / "none.ckpt")


# -- the two-phase reader ---------------------------------------------------------


def test_the_reader_reads_todays_files_and_compressed_ones(tmp_path):
    path = small_checkpoint(tmp_path / "a.ckpt")
    expected = expected_of(path)
    header, arrays = read_checkpoint(path)
    with open_checkpoint(path) as reader:
        assert reader.header == header and set(reader.names) == set(expected)
        checked = reader.arrays(expected, max_bytes=2 * sum(a.nbytes for a in arrays.values()))
    with np.load(path, allow_pickle=False) as archive:  # what numpy reads from the same file
        for name, value in checked.items():
            np.testing.assert_array_equal(value, archive[name])
            assert value.dtype == archive[name].dtype
    # an archive numpy compressed (deflate), with a Fortran-ordered array, reads the same
    squeezed = tmp_path / "z.ckpt"
    fortran = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    np.savez_compressed(squeezed, header=np.frombuffer(json.dumps(GOOD_HEADER).encode(), np.uint8), a=fortran)
    os.replace(str(squeezed) + ".npz", squeezed)
    with open_checkpoint(squeezed) as reader:
        np.testing.assert_array_equal(reader.arrays({"a": ((3, 4), "f")}, 1000)["a"], fortran)


def test_arrays_are_checked_against_what_the_caller_expects(tmp_path):
    path = tmp_path / "c.ckpt"
    write_checkpoint(path, {}, {"x": np.zeros((2, 3)), "n": np.arange(2)})
    with open_checkpoint(path) as reader:
        assert reader.arrays({"x": ((2, None), "f"), "n": ((2,), "i")}, 100)["x"].shape == (2, 3)
        bad = [
            (
                {"x": ((2, 4), "f"), "n": ((2,), "i")},
                100,
                r"'x' should have shape \(2, 4\).*declares shape \(2, 3\)",
            ),
            ({"x": ((2, 3), "i"), "n": ((2,), "i")}, 100, r"'x' should have .*dtype kind 'i'.*float64"),
            ({"x": ((2, 3), "f")}, 100, r"arrays this run does not use: \['n'\]"),
            ({"x": ((2, 3), "f"), "n": ((2,), "i"), "y": ((1,), "f")}, 100, r"no array 'y'"),
            (
                {"x": ((2, 3), "f"), "n": ((2,), "i")},
                50,
                r"declare 64 bytes; this run's state takes at most 50",
            ),
        ]
        for expected, cap, match in bad:
            with pytest.raises(CheckpointError, match=match) as info:
                reader.arrays(expected, cap)
            assert str(path) in str(info.value)


def test_a_member_declaring_a_huge_shape_is_refused_before_anything_is_allocated(tmp_path):
    path = tmp_path / "huge.ckpt"
    data = npy_header((10**12,)) + bytes(64)
    raw_zip(path, [header_member(GOOD_HEADER), ("population.npy", 0, data, len(data), zlib.crc32(data))])
    with pytest.raises(CheckpointError, match=rf"{path}.*'population' declares 8000000000000 bytes"):
        read_checkpoint(path)
    with (
        open_checkpoint(path) as reader,
        pytest.raises(CheckpointError, match=r"should have shape \(2, 4, 3\)"),
    ):
        reader.arrays({"population": ((2, 4, 3), "f")}, 10**6)
    with pytest.raises(CheckpointError, match=str(path)):
        IslandOptimizer.load(path, sphere)


BOMB_READER = textwrap.dedent(
    """
    import resource, sys
    from island_aoa.checkpoint import CheckpointError, open_checkpoint, read_checkpoint
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for attempt in (
        lambda: read_checkpoint(sys.argv[1]),
        lambda: open_checkpoint(sys.argv[1]).arrays({"population": ((None,), "f")}, 10**6),
        lambda: open_checkpoint(sys.argv[1]).arrays({"population": ((None,), "f")}, int(sys.argv[2])),
    ):
        try:
            attempt()
            print("loaded")
        except CheckpointError as exc:
            print("refused:", exc)
    print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) // 1024)
    """
)


@pytest.mark.parametrize("declared", ["honestly", "falsely"])
def test_a_zip_bomb_is_refused_quickly_without_a_large_peak(tmp_path, declared):
    total = 70 << 24  # 1.1 GiB of zeros in about 1.1 MB
    header = npy_header((total // 8 - 16,))  # exactly 128 bytes: the stream is a whole .npy file
    assert len(header) == 128
    stream = deflated_zeros(header, total)
    assert 1_000_000 < len(stream) < 2_000_000
    size = total if declared == "honestly" else 128 + 8 * 8  # "8 floats", a lie
    shown = header if declared == "honestly" else npy_header((8,))
    if declared == "falsely":  # the stream must start with the header it declares
        stream = deflated_zeros(shown, total)
    path = tmp_path / "bomb.ckpt"
    raw_zip(path, [header_member(GOOD_HEADER), ("population.npy", zipfile.ZIP_DEFLATED, stream, size, 0)])
    start = time.monotonic()
    # a lie is caught while inflating even when the byte cap would allow the whole stream
    cap = str(10**6 if declared == "honestly" else 10**10)
    run = subprocess.run(
        [sys.executable, "-c", BOMB_READER, str(path), cap], capture_output=True, text=True, timeout=120
    )
    elapsed = time.monotonic() - start
    lines = run.stdout.splitlines()
    assert run.returncode == 0, run.stderr
    assert len(lines) == 4 and all(
        line.startswith("refused: ") and str(path) in line for line in lines[:3]
    ), lines
    if declared == "falsely":
        assert "inflates past its declared 192 bytes" in lines[0]
    assert int(lines[3]) < 100, f"peak RSS grew by {lines[3]} MiB"
    assert elapsed < 60


def test_a_bare_npy_file_is_refused(tmp_path):
    path = tmp_path / "x.ckpt"
    with open(path, "wb") as handle:
        np.save(handle, np.zeros(3))
    with pytest.raises(CheckpointError, match=rf"{path}.*a single .npy array, not an .npz archive"):
        read_checkpoint(path)


def test_a_zip_that_is_not_an_npz_is_refused(tmp_path):
    path = tmp_path / "x.ckpt"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("notes.txt", "hello")
    with pytest.raises(CheckpointError, match=rf"{path}.*'notes.txt' is not an .npy array"):
        read_checkpoint(path)


@pytest.mark.parametrize(
    ("header", "match"),
    [
        (b"[" * 100_000 + b"]" * 100_000, "nested 100000 levels deep; at most 32"),
        (b'{"format": "island_aoa.checkpoint", "version": 2, "n": ' + b"7" * 5000 + b"}", "5000 digits"),
        (b'{"a": "' + b"[" * 100 + b'"}', "is not an island_aoa checkpoint"),  # brackets inside a string
        (b"\xff\xfe", "not UTF-8"),
        (b"{nope", "not valid JSON"),
    ],
)
def test_a_hostile_header_is_a_checkpoint_error(tmp_path, header, match):
    path = tmp_path / "h.ckpt"
    raw_zip(path, [header_member(header)])
    with pytest.raises(CheckpointError, match=match) as info:
        read_checkpoint(path)
    assert str(path) in str(info.value)


def test_a_header_larger_than_the_cap_is_refused_unread(tmp_path):
    path = tmp_path / "h.ckpt"
    squeeze = zlib.compressobj(9, zlib.DEFLATED, -15)
    data = (
        squeeze.compress(npy_header((HEADER_MAX_BYTES + 1,), "|u1") + b"{}") + squeeze.flush()
    )  # the rest: never read
    raw_zip(path, [("header.npy", zipfile.ZIP_DEFLATED, data, 128 + HEADER_MAX_BYTES + 1, 0)])
    with pytest.raises(CheckpointError, match=rf"header declares {HEADER_MAX_BYTES + 1} bytes"):
        read_checkpoint(path)


@pytest.mark.parametrize("descr", ["|O", "<U3", "[('a', '<f8')]", "('<f8', (3,))", "<M8[s]"])
def test_a_member_of_a_non_numeric_dtype_is_refused(tmp_path, descr):
    path = tmp_path / "d.ckpt"
    text = f"{{'descr': {descr if descr.startswith(('[', '(')) else repr(descr)}, 'fortran_order': False, 'shape': (1,), }}"
    text += " " * ((64 - (len(text) + 11) % 64) % 64) + "\n"
    data = b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode() + bytes(24)
    raw_zip(path, [header_member(GOOD_HEADER), ("x.npy", 0, data, len(data), zlib.crc32(data))])
    with pytest.raises(CheckpointError, match=rf"{path}.*'x'") as info:
        read_checkpoint(path)
    assert "pickle" not in str(info.value).lower() or "dtype" in str(info.value)


def test_a_truncated_file_is_a_checkpoint_error_at_every_length(tmp_path):
    whole = small_checkpoint(tmp_path / "a.ckpt").read_bytes()
    cut = tmp_path / "cut.ckpt"
    for length in sorted({*range(0, len(whole), max(1, len(whole) // 97)), len(whole) - 1}):
        cut.write_bytes(whole[:length])
        with pytest.raises(CheckpointError, match=str(cut)):
            read_checkpoint(cut)


@pytest.mark.parametrize("members", ["stored", "deflated"])
def test_random_bit_flips_give_a_valid_load_or_a_checkpoint_error(tmp_path, members):
    path = small_checkpoint(tmp_path / "a.ckpt")
    if members == "deflated":  # the same checkpoint, its members compressed as np.savez_compressed does
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
        np.savez_compressed(tmp_path / "z.npz", **arrays)
        os.replace(tmp_path / "z.npz", path)
    whole = bytearray(path.read_bytes())
    expected = expected_of(path)
    cap = 4 * len(whole)
    rng = np.random.default_rng(20240611)
    flipped = tmp_path / "flipped.ckpt"
    outcomes = {"loaded": 0, "refused": 0}
    for trial in range(300):
        data = bytearray(whole)
        for position in rng.integers(0, 8 * len(whole), size=1 + trial % 3):  # one to three flips
            data[position // 8] ^= 1 << (position % 8)
        flipped.write_bytes(bytes(data))
        try:
            with open_checkpoint(flipped) as reader:
                reader.arrays(expected, cap)
            read_checkpoint(flipped)
            IslandOptimizer.load(flipped, sphere).close()
            outcomes["loaded"] += 1
        except CheckpointError as exc:
            assert str(flipped) in str(exc)
            outcomes["refused"] += 1
    assert outcomes["refused"] > 150 and outcomes["loaded"] > 0, outcomes  # the zip's spare fields take flips


# -- temporary files ------------------------------------------------------------------

KILLED_WRITER = textwrap.dedent(
    """
    import os, signal, sys
    from island_aoa.atomic import atomic_path
    with atomic_path(sys.argv[1]) as tmp:
        tmp.write_bytes(b"half")
        print(tmp, flush=True)
        if sys.argv[2] == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        sys.stdin.read()  # a live writer: waits until told to finish
    """
)


def test_a_killed_writers_temporary_is_removed_by_the_next_write(tmp_path):
    target = tmp_path / "run.ckpt"
    run = subprocess.run(
        [sys.executable, "-c", KILLED_WRITER, str(target), "kill"], capture_output=True, text=True
    )
    assert run.returncode == -signal.SIGKILL
    left = tmp_path / os.path.basename(run.stdout.strip())
    assert left.exists() and left.suffix == ".ckpt"
    other_host = tmp_path / ".run-00000000-1-abcdefgh.ckpt"  # another machine's writer: never touched
    other_host.write_bytes(b"x")
    unrelated = tmp_path / ".run.ckpt.part"
    unrelated.write_bytes(b"x")
    write_bytes(target, b"new")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["run.ckpt", other_host.name, unrelated.name])


def test_a_live_writers_temporary_is_left_alone(tmp_path):
    target = tmp_path / "run.ckpt"
    live = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(target), "live"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        tmp = tmp_path / os.path.basename(live.stdout.readline().strip())
        write_bytes(target, b"mine")
        assert tmp.read_bytes() == b"half"
        with atomic_path(target) as mine:  # a writer of this process is live too
            mine.write_bytes(b"again")
            write_bytes(target, b"meanwhile")
            assert mine.exists()
    finally:
        live.communicate("", timeout=30)
    assert live.returncode == 0 and target.read_bytes() == b"half" and not tmp.exists()


# -- one run per checkpoint path ---------------------------------------------------------

LOCK_HOLDER = textwrap.dedent(
    """
    import sys
    from island_aoa.checkpoint import checkpoint_lock
    with checkpoint_lock(sys.argv[1]):
        print("locked", flush=True)
        sys.stdin.read()
    """
)


def start_holder(path):
    """A process that holds ``path``'s lock until its stdin closes."""
    return subprocess.Popen(
        [sys.executable, "-c", LOCK_HOLDER, str(path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )


def test_a_second_process_on_a_locked_checkpoint_fails_at_once(tmp_path):
    path = tmp_path / "run.ckpt"
    holder = start_holder(path)
    try:
        assert holder.stdout.readline() == "locked\n"
        start = time.monotonic()
        with pytest.raises(
            CheckpointLockedError, match=rf"{path} is in use by another run \(process {holder.pid} "
        ):
            with checkpoint_lock(path):
                pass
        assert time.monotonic() - start < 5
    finally:
        holder.kill()
        holder.wait(30)
    with checkpoint_lock(path) as lock_file:  # a killed holder leaves no lock behind
        assert lock_file.read_text() == f"{os.getpid()}\n"
    assert not lock_file.exists()


def test_the_lock_is_released_when_the_holder_finishes_and_reentry_is_refused(tmp_path):
    path = tmp_path / "run.ckpt"
    holder = start_holder(path)
    assert holder.stdout.readline() == "locked\n"
    holder.communicate("", timeout=30)
    assert holder.returncode == 0 and not (tmp_path / "run.ckpt.lock").exists()
    with checkpoint_lock(path):
        with pytest.raises(CheckpointLockedError):  # the same run twice: refused too
            with checkpoint_lock(path):
                pass


def test_a_lock_file_that_is_a_symbolic_link_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep")
    (tmp_path / "run.ckpt.lock").symlink_to(target)
    with pytest.raises(CheckpointError, match=r"cannot create the lock file"):
        with checkpoint_lock(tmp_path / "run.ckpt"):
            pass
    assert target.read_text() == "keep"
