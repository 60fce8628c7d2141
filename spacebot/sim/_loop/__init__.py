"""The compiled loop: ``_core`` (built from ``core.cpp``, ``loop.hpp`` and the headers it includes, by ``pip install``).

Use it through :mod:`spacebot.sim.engine`; ``bench_main.cpp`` is the same loop as a standalone
executable for ``spacebot bench``.
"""
