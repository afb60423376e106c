"""Atomic file writes: a reader sees the old file or the new one, never half of one.

The new content goes to a temporary file beside the target, renamed over it
once complete.  A temporary file is removed if the write fails; one left by a
writer that was killed (SIGKILL, a power cut) is removed by the next write
to the same path.  Its name says who wrote it,
``.<stem>-<host tag>-<pid>-<random><suffix>``: it is stale when the host tag
is this machine's (same host name, same process-id namespace) and no process
with that pid exists.  A live writer's pid always exists, so its file is
never taken; a file from another machine or container is never touched.

Only the standard library, so code running under another interpreter (the
mealpy environment's runner) can use it too.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "remove_stale_temporaries", "write_bytes", "write_json", "write_text"]


def _host_tag() -> str:
    """Eight hex digits naming this host and process-id namespace (pids are compared only within one)."""
    try:
        namespace = str(os.stat("/proc/self/ns/pid").st_ino)
    except OSError:
        namespace = ""
    return hashlib.sha256(f"{socket.gethostname()}/{namespace}".encode()).hexdigest()[:8]


def _pid_exists(pid: int) -> bool:
    if pid <= 0:
        return True  # not a process id: leave the file alone
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # PermissionError: it exists, owned by someone else
        return True
    return True


def _temporary_pattern(path: Path) -> re.Pattern[str]:
    suffix = path.suffix or ".tmp"
    return re.compile(rf"\.{re.escape(path.stem)}-([0-9a-f]{{8}})-([0-9]+)-[a-z0-9_]{{8}}{re.escape(suffix)}")


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files a killed writer left beside ``path``; return those removed.

    Only files named as :func:`atomic_path` names them for ``path``, with this
    host's tag and the pid of a process that no longer exists.
    """
    path = Path(path)
    pattern, tag = _temporary_pattern(path), _host_tag()
    removed: list[Path] = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match is None or match.group(1) != tag or _pid_exists(int(match.group(2))):
            continue
        with contextlib.suppress(FileNotFoundError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); rename it over ``path`` on success.

    The directory is created if missing.  If the body raises, the temporary
    file is removed and any earlier file at ``path`` is left untouched.
    Temporary files of earlier writers to ``path`` that were killed are
    removed first (see :func:`remove_stale_temporaries`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    prefix = f".{path.stem}-{_host_tag()}-{os.getpid()}-"
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=path.suffix or ".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp makes the file private; give it the permissions of any new file
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (flushed to disk before the rename)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, data: Any, **kwargs: Any) -> Path:
    """``data`` as JSON (``json.dumps`` options in ``kwargs``; indent 1 by default), written atomically as :func:`write_text` does."""
    return write_text(path, json.dumps(data, **{"indent": 1, **kwargs}))
