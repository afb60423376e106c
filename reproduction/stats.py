"""The statistics of the reproduction: rank tests, effect sizes, Holm, Friedman, bootstrap ranks.

Every comparison of two methods on one function takes its *direction* from
the ranks, never from the means: final values of stochastic optimisers are
skewed (one bad run moves a mean by orders of magnitude), so a lower mean
with runs that are mostly higher is not an improvement.  For samples ``a``
and ``b`` of final values (lower is better):

* :func:`rank_sum_p`: the two-sided Wilcoxon rank-sum p-value;
* :func:`prob_lower`: the Vargha-Delaney effect size written for
  minimisation, ``A = P(a < b) + P(a = b) / 2`` (0.5: no tendency; above
  0.5: ``a`` tends to be lower);
* :func:`hodges_lehmann`: the median of all differences ``a_i - b_j``, a
  shift estimate in the units of the values;
* :func:`holm`: Holm's step-down adjustment of a family of p-values;
* :func:`verdict`: ``"better"`` / ``"worse"`` when the adjusted p is below
  the level, in the direction of ``A``; ``"no difference"`` otherwise.

Over functions, :func:`friedman` ranks the methods by mean per function and
runs the Friedman test; :func:`bootstrap_rank_intervals` resamples the
functions to show how firm the mean ranks are.

The rules of the readings
-------------------------
Every verdict word the pages use comes from one of these functions, and
``docs/results.md`` states each rule in its method section:

* :func:`claim_verdict`: a claim "A improves on B" over a set of functions
  **holds** when A's significant wins outnumber its significant losses by a
  two-sided sign test (:func:`sign_test`, p < ``LEVEL``) over the functions
  with a significant difference, **does not hold** when the losses do, and is
  **mixed** otherwise;
* :func:`leader_verdict`: the method with the lowest mean rank is **first**
  only when a paired test over the functions separates it from the runner-up
  (the rank-sum verdicts of the pair, function by function, Holm over the
  pair's functions, then the sign test) or their bootstrap intervals do not
  overlap; otherwise it is **tied first** with every method it is not
  separated from;
* :func:`centre_biased`: a method is **centre-biased** when its shifted runs
  are significantly worse than its unshifted ones on more than half of the
  functions;
* :func:`target_verdict`: a timing target is **met** when both the
  median-against-median and the best-against-best figure pass it and (for a
  speedup) neither exceeds the ceiling measured in the same run; **not met**
  when both fail while the host could have shown it; otherwise it is **not
  shown on this host**.

>>> a, b = [1.0, 2.0, 3.0, 100.0], [4.0, 5.0, 6.0, 7.0]
>>> float(np.mean(a)) > float(np.mean(b)), prob_lower(a, b)
(True, 0.75)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "LEVEL",
    "bootstrap_rank_intervals",
    "centre_biased",
    "claim_verdict",
    "compare",
    "friedman",
    "hodges_lehmann",
    "holm",
    "leader_verdict",
    "prob_lower",
    "rank_sum_p",
    "sign_test",
    "target_verdict",
    "verdict",
]

#: The significance level of every test on the pages (after Holm's adjustment).
LEVEL = 0.05


def _sample(values: Sequence[float], name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float).reshape(-1)
    if np.any(np.isnan(v)):
        raise ValueError(f"{name} holds NaN; final values must be numbers or +inf")
    return v


def rank_sum_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Wilcoxon rank-sum p-value (``scipy.stats.mannwhitneyu``, asymptotic, tie-corrected).

    NaN when either sample has fewer than 2 values; 1 when every value of
    both samples is the same.

    >>> rank_sum_p([0.0] * 5, [0.0] * 5)
    1.0
    >>> round(rank_sum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]), 4)
    0.0122
    """
    from scipy.stats import mannwhitneyu

    a, b = _sample(a, "a"), _sample(b, "b")
    if a.size < 2 or b.size < 2:
        return float("nan")
    if np.all(np.concatenate([a, b]) == a[0]):
        return 1.0
    # +inf (a run that never saw a finite value) ranks last, as it should
    return float(mannwhitneyu(a, b, alternative="two-sided", method="asymptotic").pvalue)


def prob_lower(a: Sequence[float], b: Sequence[float]) -> float:
    """``P(a < b) + P(a = b) / 2`` over all pairs of runs: Vargha-Delaney's A for minimisation.

    >>> prob_lower([1, 2], [3, 4]), prob_lower([3, 4], [1, 2]), prob_lower([1, 2], [1, 2])
    (1.0, 0.0, 0.5)
    """
    a, b = _sample(a, "a"), _sample(b, "b")
    if a.size == 0 or b.size == 0:
        return float("nan")
    lower = (a[:, None] < b[None, :]).mean()
    equal = (a[:, None] == b[None, :]).mean()
    return float(lower + equal / 2)


def hodges_lehmann(a: Sequence[float], b: Sequence[float]) -> float:
    """The Hodges-Lehmann shift: the median of all differences ``a_i - b_j`` (negative: ``a`` lower).

    Two infinite values of the same sign differ by 0 here.

    >>> hodges_lehmann([1.0, 2.0, 3.0], [2.0, 3.0, 4.0])
    -1.0
    """
    a, b = _sample(a, "a"), _sample(b, "b")
    if a.size == 0 or b.size == 0:
        return float("nan")
    with np.errstate(invalid="ignore"):
        d = a[:, None] - b[None, :]
    d = np.where(np.isnan(d), 0.0, d)
    return float(np.median(d))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given; NaN stays NaN and is not counted.

    >>> holm([0.01, 0.04, 0.03, float("nan")])
    [0.03, 0.06, 0.06, nan]
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(~np.isnan(p))
    m = idx.size
    if m:
        order = idx[np.argsort(p[idx], kind="stable")]
        adjusted = np.maximum.accumulate((m - np.arange(m)) * p[order])
        out[order] = np.minimum(adjusted, 1.0)
    return [float(round(x, 15)) for x in out]


def verdict(a12: float, p_adjusted: float, level: float = LEVEL) -> str:
    """``"better"``, ``"worse"`` or ``"no difference"`` for the first sample against the second.

    Significant (adjusted p below ``level``) and in the direction of the
    ranks: ``a12 > 0.5`` is better (lower values), ``a12 < 0.5`` worse.

    >>> verdict(0.32, 0.01), verdict(0.79, 0.001), verdict(0.9, 0.2)
    ('worse', 'better', 'no difference')
    """
    if not (p_adjusted < level) or a12 == 0.5 or np.isnan(a12):
        return "no difference"
    return "better" if a12 > 0.5 else "worse"


def compare(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """``p`` (rank-sum), ``a12`` (:func:`prob_lower`) and ``shift`` (:func:`hodges_lehmann`) of a against b.

    >>> c = compare([1, 2, 3, 4, 5], [6, 7, 8, 9, 10])
    >>> c["a12"], c["shift"]
    (1.0, -5.0)
    """
    return {"p": rank_sum_p(a, b), "a12": prob_lower(a, b), "shift": hodges_lehmann(a, b)}


def friedman(means: Mapping[str, Sequence[float]], tested: Sequence[str] | None = None) -> dict[str, Any]:
    """Ranks per function, mean ranks, and the Friedman test over functions (the blocks).

    ``means[method]`` holds one value per function (lower is better; NaN
    ranks last).  Ties share the average rank.  The ranks are over every
    method given; the test (``scipy.stats.friedmanchisquare``, NaN with fewer
    than 3 methods or 2 functions) is over ``tested`` only (default: all),
    re-ranked among themselves.

    Returns ``methods``, ``ranks`` (method -> per-function ranks),
    ``mean_rank``, ``final_rank`` (the rank of the mean ranks, ties sharing
    the lowest), ``tested``, ``statistic`` and ``p``.

    >>> r = friedman({"a": [1, 1, 1], "b": [2, 2, 2], "c": [3, 3, 0]})
    >>> r["mean_rank"]
    {'a': 1.3333333333333333, 'b': 2.3333333333333335, 'c': 2.3333333333333335}
    >>> r["final_rank"]
    {'a': 1, 'b': 2, 'c': 2}
    """
    from scipy.stats import friedmanchisquare, rankdata

    names = list(means)
    tested = names if tested is None else [n for n in names if n in set(tested)]
    table = np.array([np.asarray(means[n], dtype=float) for n in names])  # (methods, functions)
    table = np.where(np.isnan(table), np.inf, table)
    ranks = np.column_stack([rankdata(table[:, j]) for j in range(table.shape[1])]) if table.size else table
    mean_rank = ranks.mean(axis=1) if table.size else np.zeros(len(names))
    final = rankdata(mean_rank, method="min")
    stat = p = float("nan")
    sub = np.array([table[names.index(n)] for n in tested]) if tested else np.zeros((0, 0))
    if len(tested) >= 3 and sub.shape[1] >= 2:
        finite = np.where(np.isfinite(sub), sub, np.finfo(float).max)
        try:
            res = friedmanchisquare(*finite)
            stat, p = float(res.statistic), float(res.pvalue)
        except ValueError:
            pass
    return {
        "methods": names,
        "ranks": {n: ranks[i].tolist() for i, n in enumerate(names)},
        "mean_rank": {n: float(mean_rank[i]) for i, n in enumerate(names)},
        "final_rank": {n: int(final[i]) for i, n in enumerate(names)},
        "tested": list(tested),
        "statistic": stat,
        "p": p,
    }


def bootstrap_rank_intervals(
    ranks: Mapping[str, Sequence[float]], *, resamples: int = 2000, seed: int = 0, level: float = 0.95
) -> dict[str, list[float]]:
    """Percentile intervals of each method's mean rank when the functions are resampled.

    ``ranks[method]`` are per-function ranks (as :func:`friedman` returns);
    each resample draws as many functions as there are, with replacement,
    and averages each method's ranks over them.  The interval says how much
    a mean rank depends on which functions happen to be in the table (it
    does not cover the noise of a method's few runs).

    >>> iv = bootstrap_rank_intervals({"a": [1, 1, 2], "b": [2, 2, 1]}, resamples=200)
    >>> iv["a"][0] >= 1 and iv["a"][1] <= 2
    True
    """
    names = list(ranks)
    table = np.array([np.asarray(ranks[n], dtype=float) for n in names])
    if table.size == 0:
        return {n: [float("nan"), float("nan")] for n in names}
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, table.shape[1], size=(resamples, table.shape[1]))
    means = table[:, picks].mean(axis=2)  # (methods, resamples)
    tail = (1 - level) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail], axis=1)
    return {n: [float(low[i]), float(high[i])] for i, n in enumerate(names)}


# ------------------------------------------------------------------ the rules of the readings


def sign_test(wins: int, losses: int) -> float:
    """Two-sided exact sign test of ``wins`` against ``losses`` (``scipy.stats.binomtest``, p = 1/2).

    Ties (functions without a significant difference) are left out before it,
    as the sign test does; with nothing to test the p-value is 1.

    >>> sign_test(6, 5), round(sign_test(3, 11), 4), round(sign_test(6, 0), 4), sign_test(0, 0)
    (1.0, 0.0574, 0.0312, 1.0)
    """
    from scipy.stats import binomtest

    if wins < 0 or losses < 0:
        raise ValueError(f"counts must be >= 0; got {wins}, {losses}")
    n = wins + losses
    if n == 0:
        return 1.0
    return float(binomtest(int(wins), int(n), 0.5, alternative="two-sided").pvalue)


def claim_verdict(better: int, worse: int, level: float = LEVEL) -> dict[str, Any]:
    """How a claim "A improves on B" fares, from its significant wins and losses over functions.

    ``"holds"`` when the wins significantly outnumber the losses (two-sided
    sign test, p below ``level``), ``"does not hold"`` when the losses do,
    ``"mixed"`` otherwise.  Returns the verdict with the counts and ``p_sign``.

    >>> [claim_verdict(b, w)["verdict"] for b, w in ((6, 5), (3, 11), (1, 11), (12, 1), (0, 0))]
    ['mixed', 'mixed', 'does not hold', 'holds', 'mixed']
    """
    p = sign_test(better, worse)
    if p < level and better > worse:
        v = "holds"
    elif p < level and worse > better:
        v = "does not hold"
    else:
        v = "mixed"
    return {"verdict": v, "better": int(better), "worse": int(worse), "p_sign": p}


def leader_verdict(
    order: Sequence[str],
    intervals: Mapping[str, Sequence[float]],
    pairs: Mapping[str, Mapping[str, int]],
    level: float = LEVEL,
) -> dict[str, Any]:
    """Whether the method of lowest mean rank is first, or tied first and with whom.

    Parameters
    ----------
    order : sequence of str
        The methods by mean rank, the leader first.
    intervals : mapping
        Method -> (low, high) bootstrap interval of its mean rank.
    pairs : mapping
        Method -> ``{"better": k, "worse": j}`` for every method but the
        leader: on how many functions the leader is significantly better
        and worse than it (rank-sum, Holm over the pair's functions).
    level : float
        The level of the sign test.

    Returns
    -------
    dict
        ``leader``, ``runner_up``, ``verdict`` (``"first"`` when the
        runner-up is separated from the leader, by the sign test over the
        pair's significant differences in the leader's favour or by
        intervals that do not overlap; ``"tied first"`` otherwise),
        ``tied_with`` (every method the leader is not separated from, in
        order; empty when first) and per method ``pairs`` with ``p_sign``,
        ``apart`` (intervals disjoint) and ``separated``.

    >>> iv = {"a": (1.0, 2.0), "b": (1.5, 3.0), "c": (4.0, 5.0)}
    >>> r = leader_verdict(["a", "b", "c"], iv, {"b": {"better": 4, "worse": 5}, "c": {"better": 9, "worse": 0}})
    >>> r["verdict"], r["tied_with"]
    ('tied first', ['b'])
    >>> leader_verdict(["a", "b"], iv, {"b": {"better": 7, "worse": 0}})["verdict"]
    'first'
    """
    if not order:
        raise ValueError("no methods to rank")
    leader = order[0]
    out: dict[str, Any] = {"leader": leader, "runner_up": order[1] if len(order) > 1 else None, "pairs": {}}
    for m in order[1:]:
        c = pairs[m]
        p = sign_test(c["better"], c["worse"])
        apart = bool(intervals[leader][1] < intervals[m][0])
        out["pairs"][m] = {
            "better": int(c["better"]),
            "worse": int(c["worse"]),
            "p_sign": p,
            "apart": apart,
            "separated": apart or (p < level and c["better"] > c["worse"]),
        }
    runner = out["runner_up"]
    first = runner is None or out["pairs"][runner]["separated"]
    out["verdict"] = "first" if first else "tied first"
    out["tied_with"] = [] if first else [m for m in order[1:] if not out["pairs"][m]["separated"]]
    return out


def centre_biased(worse: int, n: int) -> bool:
    """Whether significantly worse shifted runs on ``worse`` of ``n`` functions make a method centre-biased.

    The rule: on more than half of the functions.

    >>> centre_biased(3, 5), centre_biased(2, 5), centre_biased(0, 0)
    (True, False, False)
    """
    return n > 0 and 2 * worse > n


def target_verdict(
    median: float | None,
    best: float | None,
    bound: float,
    direction: str,
    ceiling: float | None = None,
) -> str:
    """``"met"``, ``"not met"`` or ``"not shown on this host"`` for a timing target.

    ``median`` is the figure read median against median, ``best`` best
    against best, ``direction`` ``">="`` (at least ``bound``), ``"<="``
    (at most) or ``"<"`` (below).  Met: both pass and, given a ``ceiling`` (what two plain
    processes gained in the same run, for a speedup), neither exceeds it.
    Not met: both fail while the host could have shown the target (the
    ceiling, if any, reaches the bound).  Anything else, including a figure
    above the ceiling or one figure passing and the other not, is not shown
    on this host.

    >>> target_verdict(1.98, 1.89, 1.85, ">=", ceiling=1.62)
    'not shown on this host'
    >>> target_verdict(42.1, 37.8, 40, ">="), target_verdict(1.42, 1.57, 2.5, "<=")
    ('not shown on this host', 'met')
    >>> target_verdict(1.68, 1.61, 1.3, "<="), target_verdict(None, None, 1.0, ">=")
    ('not met', 'not measured')
    """
    if direction not in (">=", "<=", "<"):
        raise ValueError(f"direction must be '>=', '<=' or '<'; got {direction!r}")
    if median is None or best is None:
        return "not measured"

    def ok(x: float) -> bool:
        return x >= bound if direction == ">=" else x <= bound if direction == "<=" else x < bound

    if ceiling is not None and (ceiling < bound or median > ceiling or best > ceiling):
        return "not shown on this host"
    if ok(median) and ok(best):
        return "met"
    if not ok(median) and not ok(best):
        return "not met"
    return "not shown on this host"
