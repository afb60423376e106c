"""Same seed, same numbers: the results of ``minimize`` are pinned to the last bit.

The values were recorded from the package before its internals were restructured;
a change that alters any of them changes the random stream or the arithmetic of a
method, and must say so (``docs/algorithm.md``) and update these values on purpose.
"""

import hashlib

import numpy as np
import pytest

from island_aoa import get_benchmark, minimize

# (method, function, dim): (fun, nfev, sha256 of x and history, first 24 hex digits)
PINNED = {
    ("aco", "F9", 5): (5.700327271373539, 1640, "05fca09260578e7d90a9d01c"),
    ("aco", "F5", 4): (0.8910504183194103, 1640, "fe00ba2eb4120613696a75b9"),
    ("aco", "F10", 6): (0.01470211052645043, 1640, "5de712e88658b2e99fe0a12c"),
    ("aoa", "F9", 5): (0.0, 1640, "6789c8beda82a903c87ae50e"),
    ("aoa", "F5", 4): (2.3755515439412145, 1640, "6977ea26fe54870c45f507f2"),
    ("aoa", "F10", 6): (1.1102230246251565e-14, 1640, "f4e8ff9ec6c9529f967e1628"),
    ("apaoa", "F9", 5): (0.0, 1640, "f2ad01e35b4a0e90073ad79e"),
    ("apaoa", "F5", 4): (1.7134348043730272, 1640, "c2c57020557684502974d2df"),
    ("apaoa", "F10", 6): (3.2374103398069565e-13, 1640, "53b8f0545ba4bdade295b8b9"),
    ("ga", "F9", 5): (6.007454726574059, 1640, "b06166ac7a83fdd6a511f277"),
    ("ga", "F5", 4): (0.8654798938192477, 1640, "87c28cd748ea9dd183b43a0d"),
    ("ga", "F10", 6): (0.440598697219603, 1640, "9891480e76369749c9998a84"),
    ("pso", "F9", 5): (2.0477866698949416, 1640, "6583bafc1e1262763392c46e"),
    ("pso", "F5", 4): (1.4516697610902751, 1640, "bbea515386b05565d12dc385"),
    ("pso", "F10", 6): (0.12255160500622653, 1640, "625f976c222175d311257689"),
}


def digest(res):
    data = np.ascontiguousarray(res.x).tobytes() + np.ascontiguousarray(res.history).tobytes()
    return hashlib.sha256(data).hexdigest()[:24]


@pytest.mark.parametrize(("method", "function", "dim"), sorted(PINNED))
def test_minimize_gives_the_pinned_result(method, function, dim):
    res = minimize(get_benchmark(function, dim=dim), method=method, maxiter=40, seed=7)
    fun, nfev, expected = PINNED[method, function, dim]
    assert (res.fun, res.nfev, digest(res)) == (fun, nfev, expected)


def test_apaoa_in_worker_processes_gives_the_pinned_result():
    res = minimize(get_benchmark("F10", dim=6), method="apaoa", maxiter=40, seed=7, workers=2)
    fun, nfev, expected = PINNED["apaoa", "F10", 6]
    assert (res.fun, res.nfev, digest(res)) == (fun, nfev, expected)
