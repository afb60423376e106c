"""The processes a command leaves behind, read from ``/proc`` (Linux): for tests that kill a script.

A command is started in a session of its own (:func:`start_in_session`), so
that everything it starts, directly or not, shares its session id unless it
deliberately leaves it; :func:`session_members` lists them.  :func:`kill_and_watch`
kills the command's own process (as ``kill PID`` from a shell would, not its
whole group) and reports which of the processes seen before the kill are still
alive after a grace period, and how long the last one took to go.

Usage, in a test::

    proc = start_in_session([sys.executable, "-m", "reproduction.x"])
    roles = {"spawn_main": 2, "resource_tracker": 1}  # command-line parts -> how many processes
    wait_for_tree(proc.pid, roles, timeout=60)
    watched = kill_and_watch(proc, signal.SIGKILL, grace=2.0, roles=roles)
    assert watched.remaining == [], watched.describe()

A count of processes is not a state: a pool that is starting, or being
replaced between two phases of a script, passes through counts made of other
processes.  :func:`wait_for_tree` waits for the processes of each *role*
(recognised by their command line), and :func:`kill_and_watch` given
``roles`` kills only once the whole tree exists, so what it kills is the tree
the test means.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "Watched",
    "alive",
    "children",
    "command_line",
    "kill_and_watch",
    "session_members",
    "start_in_session",
    "stop_session",
    "tree_ready",
    "wait_for_members",
    "wait_for_tree",
]


def _stat(pid: int) -> tuple[str, int, int, int] | None:
    """``(state, ppid, pgrp, session)`` of ``pid``, or None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (OSError, ValueError):
        return None
    # the command name is in parentheses and may itself hold spaces or parentheses
    fields = text[text.rindex(")") + 2 :].split()
    return fields[0], int(fields[1]), int(fields[2]), int(fields[3])


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, but not ours
        pass
    stat = _stat(pid)
    return stat is not None and stat[0] not in ("Z", "X")


def children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid``, sorted."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            stat = _stat(int(entry.name))
            if stat is not None and stat[1] == pid and stat[0] not in ("Z", "X"):
                out.append(int(entry.name))
    return sorted(out)


def session_members(sid: int) -> list[int]:
    """Live processes of session ``sid`` (the pid of the session's leader), sorted."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        stat = _stat(int(entry.name))
        if stat is not None and stat[3] == sid and stat[0] not in ("Z", "X"):
            out.append(int(entry.name))
    return sorted(out)


def command_line(pid: int) -> str:
    """The command line of ``pid`` (for messages), or ``"?"``."""
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return "?"
    return raw.replace(b"\0", b" ").decode(errors="replace").strip() or "?"


def start_in_session(cmd: Sequence[str], **kwargs) -> subprocess.Popen:
    """Start ``cmd`` as the leader of a new session (and process group), its output discarded."""
    kwargs.setdefault("stdout", subprocess.DEVNULL)
    kwargs.setdefault("stderr", subprocess.DEVNULL)
    kwargs.setdefault("stdin", subprocess.DEVNULL)
    return subprocess.Popen(list(cmd), start_new_session=True, **kwargs)


def wait_for_members(sid: int, at_least: int, timeout: float) -> list[int]:
    """Wait until session ``sid`` has ``at_least`` live processes; return them.

    Raises ``TimeoutError`` (listing what there was) if it does not happen in ``timeout`` s.
    """
    deadline = time.monotonic() + timeout
    members = session_members(sid)
    while len(members) < at_least:
        if sid not in members:
            raise RuntimeError(f"the leader of session {sid} has already ended, leaving {members}")
        if time.monotonic() > deadline:
            raise TimeoutError(
                f"session {sid} had {len(members)} processes after {timeout} s, "
                f"expected at least {at_least}: {[command_line(p) for p in members]}"
            )
        time.sleep(0.05)
        members = session_members(sid)
    return members


def tree_ready(members: Sequence[int], roles: Mapping[str, int]) -> bool:
    """Whether ``members`` hold, for each ``part: count`` of ``roles``, ``count`` processes whose command line has ``part``."""
    lines = [command_line(p) for p in members]
    return all(sum(part in line for line in lines) >= count for part, count in roles.items())


def wait_for_tree(sid: int, roles: Mapping[str, int], timeout: float) -> list[int]:
    """Wait until session ``sid`` (its leader still alive) has every role of ``roles``; return its members.

    Raises ``RuntimeError`` if the leader ends first and ``TimeoutError``
    (listing what there was) if the tree is not complete within ``timeout`` s.
    """
    deadline = time.monotonic() + timeout
    while True:
        members = session_members(sid)
        if sid not in members:
            raise RuntimeError(f"the leader of session {sid} has already ended, leaving {members}")
        if tree_ready(members, roles):
            return members
        if time.monotonic() > deadline:
            raise TimeoutError(
                f"session {sid} did not have {dict(roles)} within {timeout} s: "
                f"{[command_line(p) for p in members]}"
            )
        time.sleep(0.02)


@dataclass
class Watched:
    """What :func:`kill_and_watch` saw."""

    sig: int
    before: list[int]
    remaining: list[int] = field(default_factory=list)
    commands: dict[int, str] = field(default_factory=dict)
    #: seconds from the kill until the last process seen before it had gone (None if some remain)
    seconds: float | None = None

    def describe(self) -> str:
        left = ", ".join(f"{p} ({self.commands.get(p, '?')})" for p in self.remaining)
        return (
            f"after {signal.Signals(self.sig).name} of the leader, {len(self.remaining)} of "
            f"{len(self.before)} processes remain: {left or 'none'}"
        )


def kill_and_watch(
    proc: subprocess.Popen,
    sig: int,
    grace: float = 2.0,
    roles: Mapping[str, int] | None = None,
    timeout: float = 120.0,
) -> Watched:
    """Send ``sig`` to ``proc`` alone, then watch its session for ``grace`` seconds.

    With ``roles``, first wait (up to ``timeout`` s, see :func:`wait_for_tree`)
    until the session holds every role, and kill at once then.  Every process
    of the session seen just before the kill, and any that appeared since,
    must be gone within ``grace``; the result lists those that were not (still
    running; the caller should then :func:`stop_session`).
    """
    before = session_members(proc.pid) if roles is None else wait_for_tree(proc.pid, roles, timeout)
    watched = Watched(sig, before, commands={p: command_line(p) for p in before})
    start = time.monotonic()
    proc.send_signal(sig)
    proc.wait(timeout=grace)  # reap the leader, so that it does not linger as a zombie
    while True:
        left = sorted({p for p in before if alive(p)} | set(session_members(proc.pid)))
        elapsed = time.monotonic() - start
        if not left:
            watched.seconds = elapsed
            return watched
        if elapsed > grace:
            watched.remaining = left
            watched.commands.update({p: command_line(p) for p in left if p not in watched.commands})
            return watched
        time.sleep(0.02)


def stop_session(sid: int, pids: Sequence[int] = ()) -> None:
    """Kill whatever is left of session ``sid`` (and of ``pids``): a test's clean-up."""
    for pid in set(session_members(sid)) | set(pids):
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
