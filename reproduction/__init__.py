"""The reproduction and timing harness: what ``python -m reproduction.<script>`` runs.

It sits beside the package and is not installed (``pip install .`` ships
``island_aoa/`` only); run its scripts from the repository root, where ``-m``
finds it: ``python -m reproduction.reproduce_tables``, ``python -m
reproduction.timing``, ...  :mod:`reproduction.mealpy_bridge` runs the
``mealpy`` library in a virtual environment of its own, so that its pinned
numpy never meets ours.
"""
