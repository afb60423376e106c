"""What the scripts run: comparison tables, timings and figures.

:mod:`benchmarks.mealpy_bridge` runs the ``mealpy`` library in a
virtual environment of its own, so that its pinned numpy never meets ours.
"""
