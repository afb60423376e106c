"""``docs/results.md`` from the numbers of :func:`reproduction.tables.analyse`, through one template.

The page is ``reproduction/templates/results.md.j2``; this module gives it
its data: :func:`reading` works out, in one place, every fact the reading
states (counts of significant differences, verdicts, rank positions), and
:func:`context` builds the tables as rows of formatted cells.  Rerunning the
reproduction rewrites the page to match whatever the runs produced.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from reproduction.pages import replace_marked
from reproduction.paper import paper_float

__all__ = [
    "README_MARKERS",
    "context",
    "fmt",
    "fmt_p",
    "reading",
    "render_readme_summary",
    "render_results",
    "render_template",
    "replace_marked",
]

#: The README's results summary lies between these two lines (written by the reproduction).
README_MARKERS = (
    "<!-- results summary: written by reproduction/reproduce_tables.py -->",
    "<!-- end of results summary -->",
)

TEMPLATES = Path(__file__).with_name("templates")

GROUPS_30D = {
    "Table 4: unimodal functions, 30D": [f"F{i}" for i in range(1, 8)],
    "Table 5: multimodal functions, 30D": [f"F{i}" for i in range(8, 14)],
    "Table 6: fixed-dimension multimodal functions": [f"F{i}" for i in range(14, 19)],
}

_MARK = {"better": "**better**", "worse": "**worse**", "no difference": "—", "not tested": "not tested"}
_CLAIM = {
    "holds": "**holds**",
    "does not hold": "**does not hold**",
    "mixed": "mixed",
    "not tested": "not tested",
}


def fmt(x: Any) -> str:
    """A value as the paper prints them (``1.23e-04``); inf and NaN spelled out.

    >>> fmt(0.000123), fmt(float("inf")), fmt(None)
    ('1.23e-04', 'inf', '—')
    """
    if x is None:
        return "—"
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.2e}"


def fmt_p(p: Any) -> str:
    """A p-value to two significant digits (``—`` for none).

    >>> fmt_p(0.01834), fmt_p(3.2e-7), fmt_p(float("nan"))
    ('0.018', '3.2e-07', '—')
    """
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "—"
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


def _fa(x: float) -> str:
    return "—" if x is None or math.isnan(x) else f"{x:.2f}"


def _span(functions: Sequence[str]) -> str:
    """``"F1–F13"`` for a contiguous run of functions, else the list."""
    idx = [int(f[1:]) for f in functions]
    if idx and idx == list(range(idx[0], idx[0] + len(idx))) and len(idx) > 2:
        return f"F{idx[0]}–F{idx[-1]}"
    return ", ".join(functions)


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min"


# ------------------------------------------------------------------------- the reading


def _position(r: Mapping[str, Any], name: str) -> dict[str, Any]:
    """``name``'s place in ranking ``r`` by mean rank (descriptive: ties share the higher place),
    with the leader's verdict."""
    return {
        "name": name,
        "mean_rank": r["mean_rank"][name],
        "position": r["final_rank"][name],
        "of": len(r["methods"]),
        "interval": r["intervals"][name],
        "untested": r["untested"],
        "p": r["p"],
        "leader": _leader(r),
    }


def _leader(r: Mapping[str, Any]) -> dict[str, Any] | None:
    """The leader's verdict of ranking ``r`` (computed by the analysis) with the figures beside it."""
    led = r.get("leader")
    if not led:
        return None
    lead, runner = led["leader"], led["runner_up"]
    pair = led["pairs"].get(runner, {}) if runner else {}
    return {
        "method": lead,
        "verdict": led["verdict"],
        "tied_with": list(led["tied_with"]),
        "mean_rank": r["mean_rank"][lead],
        "interval": r["intervals"][lead],
        "runner_up": runner,
        "runner_rank": r["mean_rank"][runner] if runner else float("nan"),
        "runner_interval": r["intervals"][runner] if runner else [float("nan")] * 2,
        "apart": pair.get("apart"),
        "better": pair.get("better"),
        "worse": pair.get("worse"),
        "not_tested": pair.get("not tested", 0),
        "n": pair.get("n"),
        "p_sign": pair.get("p_sign"),
        "separated_by": "intervals" if pair.get("apart") else "test" if pair.get("separated") else None,
    }


def reading(res: Mapping[str, Any]) -> dict[str, Any]:
    """Every fact the page's reading states, taken from the numbers in one place.

    Returns a dict of plain values; the template only words them.  Every
    verdict here was computed by the analysis with the rules of
    :mod:`reproduction.stats` (``claims``, ``leader``, ``biased`` in the
    results); this function only gathers them with their figures.
    """
    t = res["tables_4_6"]
    claims = t["claims"]
    paper_wins = paper_total = 0
    for r in t["rows"]:
        p = r.get("paper")
        if p:
            paper_total += 1
            paper_wins += paper_float(p["APAOA"][0]) < paper_float(p["AOA"][0])
    out: dict[str, Any] = {
        "equal": {**t["counts"]["APAOA"], **claims["APAOA"]},
        "paper_budget": {**t["counts"]["APAOA 4×40"], **claims["APAOA 4×40"]},
        "mean_lower": {k: sum(c["mean_lower"] for c in v) for k, v in t["comparisons"].items()},
        # the audit's case: a lower mean whose runs are mostly higher
        "mean_against_ranks": {
            k: [c["function"] for c in v if c["mean_lower"] != (c["a12"] > 0.5) and c["a12"] != 0.5]
            for k, v in t["comparisons"].items()
        },
        "paper_wins": paper_wins,
        "paper_total": paper_total,
        "not_comparable": [r["function"] for r in t["rows"] if not r["paper_comparable"]],
    }
    t8 = res["table_8"]
    out["table_8"] = None
    if t8["methods"]:
        fam = t8["head_to_head_family"]
        runs = {label: m["runs"] for label, m in t8["methods"].items()}
        vs_aoa = t8["head_to_head_claims"].get("AOA")
        out["table_8"] = {
            "all": _position(t8["friedman_all"], "APAOA"),
            "paper_set": _position(t8["friedman_paper_set"], "APAOA")
            if len(t8["friedman_paper_set"]["methods"]) > 1
            else None,
            "paper_named": _position(t8["friedman_paper_named"], "APAOA")
            if len(t8["friedman_paper_named"]["methods"]) > 1
            else None,
            "stand_ins": t8["stand_ins"],
            "runs": runs,
            "full_runs": max(runs.values()),
            "firsts": [
                f for i, f in enumerate(t8["functions"]) if t8["friedman_all"]["ranks"]["APAOA"][i] == 1
            ],
            "family": fam,
            "untested_h2h": [label for label in t8["head_to_head"] if label not in fam["methods_tested"]],
            "aoa": {
                **vs_aoa,
                "mean_rank": t8["friedman_all"]["mean_rank"]["AOA"],
                "interval": t8["friedman_all"]["intervals"]["AOA"],
            }
            if vs_aoa
            else None,
        }
    ab = res["ablation"]
    out["ablation"] = {
        "base": ab["base"],
        "counts": {v: {**c, **ab["claims"][v]} for v, c in ab["counts"].items()},
        "variants": [v for v in ab["variants"] if v != ab["base"]],
    }
    cc = res.get("crosscheck")
    out["crosscheck"] = (
        {
            "different": cc["counts"]["better"] + cc["counts"]["worse"],
            "n": cc["counts"]["n"],
            "runs": cc["runs"],
        }
        if cc
        else None
    )
    cb = res["centre_bias"]
    fu, fs = cb["friedman_unshifted"], cb["friedman_shifted"]

    def entry(m: str) -> dict[str, Any]:
        c = cb["counts"][m]
        return {
            "method": m,
            "worse": c["worse"],
            "better": c["better"],
            "not_tested": c["not tested"],
            "n": c["n"],
            "runs": cb["runs"][m],
            "factor": cb["geomean_ratio"][m],
            "median_factor": cb["geomean_median_ratio"][m],
            "finite": math.isfinite(cb["geomean_ratio"][m]),
            "median_finite": math.isfinite(cb["geomean_median_ratio"][m]),
            "from": fu["mean_rank"][m],
            "to": fs["mean_rank"][m],
        }

    biased = [m for m in cb["methods"] if cb["biased"][m]]
    others = [m for m in cb["methods"] if not cb["biased"][m]]
    by_worse: dict[int, list[str]] = {}
    for m in others:
        if cb["counts"][m]["not tested"] < cb["counts"][m]["n"]:
            by_worse.setdefault(cb["counts"][m]["worse"], []).append(m)
    top8 = out["table_8"]["all"]["leader"] if out["table_8"] else None
    package = [m for m in cb.get("package_methods", []) if m in cb["methods"]]
    out["centre_bias"] = {
        "functions": cb["functions"],
        "dim": cb["dim"],
        "family": cb["family"],
        "biased": [entry(m) for m in sorted(biased, key=lambda m: (-cb["counts"][m]["worse"], m))],
        "not_shown": [
            {"worse": k, "methods": [entry(m) for m in by_worse[k]]} for k in sorted(by_worse, reverse=True)
        ],
        "untested": [entry(m) for m in others if cb["counts"][m]["not tested"] == cb["counts"][m]["n"]],
        "n_methods": len(cb["methods"]),
        "n_functions": len(cb["functions"]),
        "table_8_first": entry(top8["method"]) if top8 and top8["method"] in cb["methods"] else None,
        "table_8_first_biased": bool(top8 and cb["biased"].get(top8["method"])),
        "package_biased": [entry(m) for m in package if cb["biased"][m]],
        "package_clear": [entry(m) for m in package if not cb["biased"][m] and cb["counts"][m]["worse"] == 0],
        "package_other": [entry(m) for m in package if not cb["biased"][m] and cb["counts"][m]["worse"] > 0],
        "unshifted": _leader(fu),
        "shifted": _leader(fs),
    }
    return out


# ---------------------------------------------------------------------------- tables


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> dict[str, Any]:
    return {"head": list(head), "rows": [[str(c) for c in r] for r in rows]}


def _tables_4_6(res: Mapping[str, Any]) -> list[dict[str, Any]]:
    t = res["tables_4_6"]
    by_f = {r["function"]: r for r in t["rows"]}
    comp = {label: {c["function"]: c for c in v} for label, v in t["comparisons"].items()}
    groups = []
    for title, fs in GROUPS_30D.items():
        fs = [f for f in fs if f in by_f]
        if not fs:
            continue
        rows = []
        for f in fs:
            r = by_f[f]
            for label, m in r["methods"].items():
                paper = r["paper"].get("AOA" if label == "AOA" else "APAOA", ["—"] * 3)
                c = comp.get(label, {}).get(f)
                mark = "" if r["paper_comparable"] else " †"
                rows.append(
                    [
                        (f + mark) if label == "AOA" else "",
                        label,
                        fmt(m["mean"]),
                        fmt(m["std"]),
                        fmt(m["median"]),
                        fmt(m["best"]),
                        _fa(c["a12"]) if c else "",
                        fmt(c["shift"]) if c else "",
                        fmt_p(c["p"]) if c else "",
                        fmt_p(c["p_holm"]) if c else "",
                        _MARK[c["verdict"]] if c else "",
                        *paper,
                    ]
                )
        groups.append(
            {
                "title": title,
                "table": _table(
                    [
                        "F",
                        "method",
                        "Ave",
                        "Std",
                        "Median",
                        "Best",
                        "A",
                        "HL shift",
                        "p",
                        "p Holm",
                        "vs AOA",
                        "paper Ave",
                        "paper Std",
                        "paper Best",
                    ],
                    rows,
                ),
            }
        )
    return groups


def _table_8(res: Mapping[str, Any]) -> dict[str, Any]:
    t8 = res["table_8"]
    fa = t8["friedman_all"]
    labels = list(t8["methods"])
    full_runs = max((t8["methods"][label]["runs"] for label in labels), default=0)
    nf = len(t8["functions"])
    runs_rows = []
    for label in labels:
        m = t8["methods"][label]
        why = "—"
        if m["runs"] < full_runs:
            why = (
                f"{m['runs']} runs × {nf} functions took {m['seconds_total'] / 60:.0f} min; "
                f"{full_runs} would take about {m['seconds_total'] / m['runs'] * full_runs / 60:.0f} min"
            )
        runs_rows.append(
            [
                label,
                m["runs"],
                "/".join(f"{n:,}" for n in m["nfev"]),
                m["epochs"],
                f"{m['seconds_per_run']:.1f}",
                f"{m['seconds_total'] / 60:.1f}",
                why,
                "no" if label in fa["untested"] else "yes",
                m["note"] or "—",
            ]
        )
    blocks = []
    for start in range(0, len(labels), 4):
        block = labels[start : start + 4]
        head = ["F"] + [f"{b} {c}" for b in block for c in ("Ave", "Std", "Rank")]
        rows = []
        for i, f in enumerate(t8["functions"]):
            row = [f + (" †" if f == "F6" else "")]
            for b in block:
                s = t8["methods"][b]["functions"][f]
                row += [fmt(s["mean"]), fmt(s["std"]) if s["n"] > 1 else "—", f"{fa['ranks'][b][i]:g}"]
            rows.append(row)
        rows.append(["**Mean rank**"] + [c for b in block for c in ("", "", f"**{fa['mean_rank'][b]:.2f}**")])
        rows.append(
            ["95 % interval"]
            + [c for b in block for c in ("", "", "{:.2f}–{:.2f}".format(*fa["intervals"][b]))]
        )
        rows.append(["**Rank**"] + [c for b in block for c in ("", "", f"**{fa['final_rank'][b]}**")])
        blocks.append(_table(head, rows))
    claims = t8["head_to_head_claims"]
    h2h_rows = [
        [
            label,
            c["better"],
            c["worse"],
            c["no difference"],
            c["not tested"],
            fmt_p(claims[label]["p_sign"]),
            _CLAIM[claims[label]["verdict"]],
        ]
        for label, c in t8["head_to_head_counts"].items()
    ]
    fp, fn, pr = t8["friedman_paper_set"], t8["friedman_paper_named"], t8["paper_reranked"]
    beside = []
    for paper_name, (mean_rank, rank) in t8["paper_mean_rank"].items():
        ours = next((m for m in fp["methods"] if m == paper_name or m.startswith(paper_name + " (")), None)

        def cell(r: Mapping[str, Any], label: str | None) -> str:
            if label is None or label not in r["mean_rank"]:
                return "not run" if label is None else "—"
            lo, hi = r["intervals"][label]
            return f"{r['mean_rank'][label]:.2f} ({r['final_rank'][label]}; {lo:.2f}–{hi:.2f})"

        beside.append(
            [
                paper_name + (f" → {ours}" if ours and ours != paper_name else ""),
                f"{mean_rank} ({rank})",
                f"{pr['mean_rank'][paper_name]:.2f} ({pr['final_rank'][paper_name]})",
                cell(fp, ours),
                cell(fn, ours),
                cell(fa, ours),
            ]
        )
    early = [label for label, m in t8["methods"].items() if len(m["nfev"]) > 1]
    return {
        "runs": _table(
            [
                "method",
                "runs",
                "evaluations per run",
                "iterations / epochs",
                "s per run",
                "total min",
                "why fewer runs",
                "in the Friedman test",
                "what ran",
            ],
            runs_rows,
        ),
        "full_runs": full_runs,
        "blocks": blocks,
        "head_to_head": _table(
            [
                "APAOA against",
                "better",
                "worse",
                "no difference",
                "not tested",
                "sign test p",
                "claim: APAOA better",
            ],
            h2h_rows,
        ),
        "beside": _table(
            [
                "algorithm",
                "paper, printed",
                "paper means re-ranked",
                "ours, paper's 8 (MTDE → IMODE)",
                "ours, paper's 7 named (no stand-in)",
                "ours, all",
            ],
            beside,
        ),
        "early": early,
    }


def _crosscheck(res: Mapping[str, Any]) -> dict[str, Any] | None:
    cc = res.get("crosscheck")
    if not cc:
        return None
    rows = [
        [
            r["function"],
            fmt(r["ours"]["mean"]),
            fmt(r["ours"]["std"]),
            fmt(r["mealpy"]["mean"]),
            fmt(r["mealpy"]["std"]),
            _fa(r["a12"]),
            fmt_p(r["p"]),
            fmt_p(r["p_holm"]),
        ]
        for r in cc["rows"]
    ]
    return _table(
        ["F", "ours Ave", "ours Std", "mealpy Ave", "mealpy Std", "A (ours lower)", "p", "p Holm"], rows
    )


def _study(st: Mapping[str, Any]) -> dict[str, Any]:
    fr = st["friedman"]
    rows = [
        [f] + [f"{fmt(st['summaries'][v][f]['mean'])} ({fr['ranks'][v][i]:g})" for v in st["variants"]]
        for i, f in enumerate(st["functions"])
    ]
    rows.append(["**mean rank**"] + [f"**{fr['mean_rank'][v]:.2f}**" for v in st["variants"]])
    rows.append(["95 % interval"] + ["{:.2f}–{:.2f}".format(*fr["intervals"][v]) for v in st["variants"]])
    out = {"table": _table(["F"] + list(st["variants"]), rows), "statistic": fr["statistic"], "p": fr["p"]}
    if "counts" in st:
        out["counts"] = _table(
            [f"against {st['base']}", "better", "worse", "no difference", "sign test p", "improves on it"],
            [
                [
                    v,
                    c["better"],
                    c["worse"],
                    c["no difference"],
                    fmt_p(st["claims"][v]["p_sign"]),
                    _CLAIM[st["claims"][v]["verdict"]],
                ]
                for v, c in st["counts"].items()
            ],
        )
    return out


def _centre_bias(res: Mapping[str, Any]) -> dict[str, Any]:
    cb = res["centre_bias"]
    rows = []
    for r in cb["rows"]:
        for i, m in enumerate(cb["methods"]):
            e = r["methods"][m]
            rows.append(
                [
                    r["function"] if i == 0 else "",
                    m,
                    cb["runs"][m],
                    fmt(e["unshifted"]["mean"]),
                    fmt(e["unshifted"]["median"]),
                    fmt(e["shifted"]["mean"]),
                    fmt(e["shifted"]["median"]),
                    fmt(e["ratio"]),
                    fmt_p(e["p_holm"]),
                    {"better": "shifted lower", "worse": "shifted higher"}.get(
                        e["verdict"], _MARK[e["verdict"]]
                    ),
                ]
            )
    fu, fs = cb["friedman_unshifted"], cb["friedman_shifted"]
    gm, gmm, counts = cb["geomean_ratio"], cb["geomean_median_ratio"], cb["counts"]

    def reads(m: str) -> str:
        if counts[m]["not tested"] == counts[m]["n"]:
            return "not tested"
        return "**centre-biased**" if cb["biased"][m] else "not shown"

    summary_rows = [
        [
            m,
            cb["runs"][m],
            *(
                ["—", "—"]
                if counts[m]["not tested"] == counts[m]["n"]
                else [
                    f"{counts[m]['worse']} of {counts[m]['n']}",
                    f"{counts[m]['better']} of {counts[m]['n']}",
                ]
            ),
            fmt(gm[m]),
            fmt(gmm[m]),
            f"{fu['mean_rank'][m]:.2f}",
            f"{fs['mean_rank'][m]:.2f}",
            "no" if m in fs["untested"] else "yes",
            reads(m),
        ]
        for m in sorted(
            cb["methods"],
            key=lambda m: (-counts[m]["worse"], -gm[m] if not math.isnan(gm[m]) else 0, m),
        )
    ]
    return {
        "table": _table(
            [
                "F",
                "method",
                "runs",
                "unshifted Ave",
                "unshifted Median",
                "shifted Ave",
                "shifted Median",
                "ratio of means",
                "p Holm",
                "shifted vs unshifted",
            ],
            rows,
        ),
        "summary": _table(
            [
                "method",
                "runs",
                "shifted significantly worse",
                "shifted significantly better",
                "ratio of means (geometric mean over F)",
                "ratio of medians (geometric mean over F)",
                "mean rank unshifted",
                "mean rank shifted",
                "in the Friedman test",
                "reading",
            ],
            summary_rows,
        ),
        "p_unshifted": fu["p"],
        "p_shifted": fs["p"],
    }


def _peers() -> dict[str, Any]:
    """The paper's peers as mealpy runs them: what each code does, its settings beside Table 7."""
    from reproduction.mealpy_bridge import MEALPY_ALGORITHMS, MEALPY_VERSION, PAPER_PEERS, PEER_CODE
    from reproduction.paper import PAPER_TABLE_7

    rows = []
    for paper_name, key in PAPER_PEERS.items():
        does, settings = PEER_CODE[key]
        algorithm = MEALPY_ALGORITHMS[key]
        rows.append(
            [
                paper_name if paper_name == key else f"{paper_name} → {key}",
                f"`{algorithm.class_name}` (`{algorithm.module}`)",
                does,
                PAPER_TABLE_7[paper_name],
                settings,
            ]
        )
    return {
        "version": MEALPY_VERSION,
        "table": _table(["paper", "mealpy class", "what the code does", "paper's Table 7", "as run"], rows),
    }


def _budget_line(res: Mapping[str, Any]) -> dict[str, Any]:
    """The evaluations per run, and the methods that spent another number, from the counts recorded."""
    ev = res["evaluations"]
    others = {label: n for label, n in ev.items() if n != [res["budget"]]}
    return {
        "standard": res["budget"],
        "exceptions": [
            {"method": label, "nfev": "–".join(f"{x:,}" for x in ([min(n), max(n)] if len(n) > 1 else n))}
            for label, n in others.items()
        ],
    }


def context(res: Mapping[str, Any], meta: Mapping[str, Any], figures: Mapping[str, str]) -> dict[str, Any]:
    """Everything the template of ``results.md`` uses."""
    inv = meta.get("invocations", [])
    return {
        "res": res,
        "meta": meta,
        "machine": meta["machine"],
        "mealpy_versions": meta.get("mealpy_versions") or {},
        "wall": _minutes(sum(i["wall_seconds"] for i in inv)),
        "computed": sum(i["computed"] for i in inv),
        "loads": [
            "not recorded"
            if i.get("load_before") is None
            else f"{i['load_before']:.1f} → {i['load_after']:.1f}"
            for i in inv
        ],
        "worker_time": _minutes(meta["worker_seconds"]),
        "budget": _budget_line(res),
        "figures": figures,
        "r": reading(res),
        "tables_4_6": _tables_4_6(res),
        "table_8": _table_8(res),
        "crosscheck": _crosscheck(res),
        "ablation": _study(res["ablation"]),
        "sensitivity": {k: _study(v) for k, v in res["sensitivity"].items()},
        "centre_bias": _centre_bias(res),
        "peers": _peers(),
        "span_8": _span(res["table_8"]["functions"]),
        "span_ablation": _span(res["ablation"]["functions"]),
    }


def _verb(verdict: str) -> str:
    """A claim's verdict as the verb of a sentence, bold: "**holds**", "is **mixed**".

    >>> _verb("does not hold"), _verb("mixed")
    ('**does not hold**', 'is **mixed**')
    """
    return f"**{verdict}**" if verdict in ("holds", "does not hold") else f"is **{verdict}**"


def _md_table(table: Mapping[str, Any]) -> str:
    lines = ["| " + " | ".join(table["head"]) + " |", "|" + "---|" * len(table["head"])]
    lines += ["| " + " | ".join(r) + " |" for r in table["rows"]]
    return "\n".join(lines)


def _environment() -> Any:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,  # markdown, not HTML
    )
    env.filters.update({"fmt": fmt, "fmt_p": fmt_p, "md": _md_table, "r2": _fa, "span": _span, "verb": _verb})
    return env


def render_results(res: Mapping[str, Any], meta: Mapping[str, Any], figures: Mapping[str, str]) -> str:
    """The whole of ``results.md``, from ``reproduction/templates/results.md.j2``.

    Parameters
    ----------
    res : mapping
        :func:`~reproduction.tables.analyse`'s output.
    meta : mapping
        ``command``, ``machine``, ``invocations``, ``cells_total``,
        ``worker_seconds``, ``processes`` and ``mealpy_versions``.
    figures : mapping
        Section title -> relative path of its PNG.
    """
    return render_template("results.md.j2", **context(res, meta, figures))


def render_template(name: str, **context: Any) -> str:
    """Template ``name`` of ``reproduction/templates`` rendered, one blank line between blocks
    whatever its conditionals left."""
    text = _environment().get_template(name).render(**context)
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    return text


def render_readme_summary(res: Mapping[str, Any]) -> str:
    """The README's results summary, from :func:`reading` (``templates/readme-summary.md.j2``)."""
    return _environment().get_template("readme-summary.md.j2").render(r=reading(res)).strip() + "\n"
