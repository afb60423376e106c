"""What the generated pages share: blocks that one script writes into another's page, the load,
the way they print microseconds, and the environment of a fresh interpreter that measures this checkout.

A block is the text between ``<!-- name:begin -->`` and ``<!-- name:end -->``
lines.  :func:`update_marked` rewrites one block of a page file (the script
that owns the block); :func:`keep_marked_blocks` carries the blocks of the old
page into a freshly rendered one (the script that owns the page);
:func:`replace_marked` is the splice itself, between any two marker lines.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from island_aoa.atomic import write_bytes

#: the checkout's root: the folder that holds ``island_aoa/`` and ``reproduction/``
ROOT = Path(__file__).resolve().parents[1]

__all__ = [
    "checkout_env",
    "keep_marked_blocks",
    "load_average",
    "microseconds",
    "replace_marked",
    "update_marked",
    "verdict_cell",
]

_MARKED = re.compile(r"<!-- (?P<name>[\w-]+):begin -->\n(?P<body>.*?)\n<!-- (?P=name):end -->", re.S)


def update_marked(path: Path, name: str, text: str) -> bool:
    """Replace what lies between ``<!-- name:begin -->`` and ``<!-- name:end -->`` in ``path``; False if absent."""
    if not path.exists():
        return False
    try:
        page = replace_marked(
            path.read_text(), text + "\n", (f"<!-- {name}:begin -->", f"<!-- {name}:end -->")
        )
    except ValueError:
        return False
    write_bytes(path, page.encode())
    return True


def replace_marked(text: str, body: str, markers: tuple[str, str], name: str = "the page") -> str:
    """``text`` with what lies between the two marker lines replaced by ``body``.

    Raises
    ------
    ValueError
        Naming ``name``, if the markers are missing or out of order.

    >>> replace_marked("a\\n<s>\\nold\\n<e>\\nb", "new\\n", ("<s>", "<e>"))
    'a\\n<s>\\nnew\\n<e>\\nb'
    """
    start, end = markers
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"{name} has no section between {start!r} and {end!r}")
    return text[: i + len(start)] + "\n" + body + text[j:]


def keep_marked_blocks(page: str, old: str) -> str:
    r"""``page`` with each ``<!-- name:begin -->`` ... ``<!-- name:end -->`` block taken from ``old`` where it has one.

    Examples
    --------
    >>> new = "a\n<!-- x:begin -->\nnot measured\n<!-- x:end -->\nb"
    >>> keep_marked_blocks(new, "<!-- x:begin -->\n12 ms\n<!-- x:end -->")
    'a\n<!-- x:begin -->\n12 ms\n<!-- x:end -->\nb'
    """
    kept = {m["name"]: m["body"] for m in _MARKED.finditer(old)}

    def swap(match: re.Match) -> str:
        name = match["name"]
        if name not in kept:
            return match.group(0)
        return f"<!-- {name}:begin -->\n{kept[name]}\n<!-- {name}:end -->"

    return _MARKED.sub(swap, page)


def load_average() -> list[float] | None:
    """The 1, 5 and 15-minute load averages, rounded to 0.01; None where the platform has none."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def microseconds(seconds: float) -> str:
    """``seconds`` as the pages print a short time.

    >>> microseconds(2.5e-5)
    '25.0 µs'
    """
    return f"{seconds * 1e6:.1f} µs"


def verdict_cell(verdict: str) -> str:
    """A target's verdict as a table cell: "not met" in bold, the others as they are.

    >>> verdict_cell("not met"), verdict_cell("not shown on this host")
    ('**not met**', 'not shown on this host')
    """
    return "**not met**" if verdict == "not met" else verdict


def checkout_env() -> dict[str, str]:
    """This process's environment with the checkout's root first on ``PYTHONPATH``, for a fresh interpreter."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    return env
