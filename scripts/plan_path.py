"""Plan a robot path on a built-in scene or a scene file, print it and draw it.

    python scripts/plan_path.py                              # APAOA on paper7, homotopy seeding
    python scripts/plan_path.py --scene yarpiz3 --method pso --seed 3 --workers 1
    python scripts/plan_path.py --scene-file my_scene.json --robot-radius 0.1 --out results/

The same as ``island-aoa plan`` (see ``island_aoa/cli.py`` for the options and
the exit status): prints the length, the exact optimum, the ratio, the collision
status and the time, and writes a figure and a JSON summary into --out (out/).
"""

from __future__ import annotations

import sys

from island_aoa.cli import main

if __name__ == "__main__":
    sys.exit(main(["plan", *sys.argv[1:]], prog="plan_path.py"))
