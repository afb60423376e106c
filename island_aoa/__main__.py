"""``python -m island_aoa``: minimise a benchmark and print the result."""

from __future__ import annotations

import argparse
import time

from . import minimize
from .methods import METHODS


def main(argv: list[str] | None = None) -> None:
    from .benchmarks import BENCHMARKS, get_benchmark

    parser = argparse.ArgumentParser(prog="python -m island_aoa", description=__doc__)
    parser.add_argument("--function", default="F9", choices=sorted(BENCHMARKS, key=lambda k: int(k[1:])))
    parser.add_argument("--dim", type=int, default=None, help="dimension (F1-F13 only; default 30)")
    parser.add_argument("--method", default="apaoa", choices=sorted(METHODS))
    parser.add_argument("--maxiter", type=int, default=500)
    parser.add_argument("--pop-size", type=int, default=40)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    problem = get_benchmark(args.function, args.dim)
    start = time.perf_counter()
    res = minimize(
        problem,
        method=args.method,
        maxiter=args.maxiter,
        pop_size=args.pop_size,
        workers=args.workers,
        seed=args.seed,
    )
    elapsed = time.perf_counter() - start
    print(
        f"{args.method} on {problem.name} ({problem.dim}D), pop {args.pop_size}, "
        f"{args.maxiter} iterations, seed {args.seed}"
    )
    print(f"  fun   = {res.fun:.6g}   (known minimum {problem.f_min})")
    print(f"  nfev  = {res.nfev}, nit = {res.nit}, time = {elapsed:.3f} s")
    print(f"  {res.message}")


if __name__ == "__main__":
    main()
