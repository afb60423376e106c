"""Cost of one APAOA step (pop 40 x 30D, F1), its numpy limit, a full run beside mealpy, and the import.

    python -m reproduction.bench_step                          # print the figures
    python -m reproduction.bench_step --mealpy-env /work/mealpy-env --create-mealpy-env
                                                          # beside mealpy 3.0.3 OriginalAOA
    python -m reproduction.bench_step --mealpy-env ENV --write # and write docs/performance-step.{json,md}
    python -m reproduction.bench_step --render                 # regenerate the page from the committed JSON
    python -m reproduction.bench_step --quick                  # a few rounds, 50 iterations (for tests)

mealpy pins numpy < 1.27, so it runs in a virtual environment of its own that
this script creates on request (--create-mealpy-env); it is never a dependency.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from island_aoa.atomic import write_json, write_text
from reproduction.bench import performance_section, render_markdown, run_bench

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _print(data: dict) -> None:
    s, lim, imp, fig = data["step"], data["limit"], data["imports"], data["figures"]
    st = data["settings"]
    print(f"python {data['machine']['python']}, numpy {data['machine']['numpy']}, load {data['load_before']}")
    print(f"{st['function']}, {st['dim']}D, pop {st['pop_size']}, {st['maxiter']} iterations\n")
    for m in ("apaoa", "aoa"):
        t = s[f"{m} iteration"]
        print(
            f"one {m:5s} iteration: best {t['best'] * 1e6:7.1f} us, median {t['median'] * 1e6:7.1f} us (CPU)"
        )
    for m in ("apaoa", "aoa"):
        t = s[f"{m} ask"]
        print(
            f"one {m:5s} ask      : best {t['best'] * 1e6:7.1f} us, median {t['median'] * 1e6:7.1f} us (CPU)"
        )
    parts = data["parts"]
    for part in parts["apaoa"]:
        a, b = parts["apaoa"][part]["median"] * 1e6, parts["aoa"][part]["median"] * 1e6
        print(
            f"part {part:14s}: APAOA {a:6.1f} us, AOA {b:6.1f} us, APAOA adds {a - b:+6.1f} us (median CPU)"
        )
    for m in ("apaoa", "aoa"):
        t = data["full_run"][m]
        print(f"full {m:5s} run     : best {t['best'] * 1e3:7.1f} ms, median {t['median'] * 1e3:7.1f} ms")
    coords = st["pop_size"] * st["dim"]
    print(
        f"\nper coordinate: APAOA step {s['apaoa ask']['median'] / coords * 1e9:.1f} ns, numpy bound (candidates "
        f"formula) {lim['candidates']['median'] / coords * 1e9:.1f} ns, one numpy pass "
        f"{lim['one pass']['median'] / coords * 1e9:.1f} ns"
    )
    print(
        f"import numpy {imp['numpy']['import']['median'] * 1e3:.0f} ms, import island_aoa "
        f"{imp['island_aoa']['import']['median'] * 1e3:.0f} ms (medians, fresh interpreters)"
    )
    print(
        f"\nAPAOA/AOA: ask {fig['step_ratio']:.2f}x, iteration {fig['iteration_ratio']:.2f}x; "
        f"import island_aoa / import numpy {fig['import_ratio']:.2f}x"
    )
    if fig["mealpy_ratio"] is not None:
        mp = data["mealpy"]
        print(
            f"beside mealpy {mp['versions'].get('mealpy')} OriginalAOA (median {mp['mealpy']['median']:.3f} s): "
            f"APAOA {fig['mealpy_ratio']:.1f}x faster, AOA {fig['mealpy_ratio_aoa']:.1f}x (median/median)"
        )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="few rounds and 50 iterations (for tests)")
    parser.add_argument("--mealpy-env", help="path of the mealpy virtual environment")
    parser.add_argument("--create-mealpy-env", action="store_true", help="create it if missing (needs PyPI)")
    parser.add_argument("--seeds", type=int, default=5, help="full runs per method (and mealpy runs)")
    parser.add_argument("--write", action="store_true", help="write docs/performance-step.json and .md")
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument("--markdown", type=Path, help="write the page to this file")
    parser.add_argument("--render", action="store_true", help="only regenerate the page from the JSON file")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1; got {args.seeds}")
    if args.create_mealpy_env and not args.mealpy_env:
        parser.error("--create-mealpy-env needs --mealpy-env PATH")
    json_path = args.json or (DOCS / "performance-step.json" if args.write or args.render else None)
    md_path = args.markdown or (DOCS / "performance-step.md" if args.write or args.render else None)

    if args.render:
        data = json.loads(Path(json_path).read_text())
    else:
        if args.mealpy_env and args.create_mealpy_env:
            from reproduction.mealpy_bridge import ensure_mealpy_env

            ensure_mealpy_env(args.mealpy_env)
        data = run_bench(
            quick=args.quick,
            mealpy_env=args.mealpy_env,
            seeds=args.seeds,
            progress=lambda msg: print(f"measuring: {msg}", file=sys.stderr, flush=True),
        )
        _print(data)
        if json_path is not None:
            write_json(json_path, data, indent=1)
    if md_path is not None:
        write_text(
            md_path, render_markdown(data, json_name=Path(json_path).name if json_path else "the JSON")
        )
        print(f"wrote {md_path}")
    if md_path == DOCS / "performance-step.md":  # the docs' own figures: the step's block on performance.md
        from reproduction.pages import update_marked

        if update_marked(DOCS / "performance.md", "serial-step", performance_section(data)):
            print(f"wrote {DOCS / 'performance.md'} (the serial-step block)")


if __name__ == "__main__":
    main()
