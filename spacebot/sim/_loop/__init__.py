"""The compiled loop: ``_core`` (built from ``loop.hpp`` and ``core.cpp`` by ``pip install``).

Use it through :mod:`spacebot.sim.engine`; ``bench_main.cpp`` is the same loop as a standalone
executable for ``spacebot bench``.
"""
