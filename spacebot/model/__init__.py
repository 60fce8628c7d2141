"""The robot model: parameters (Table I and assumed), the appendage (eq. 1-3, beam fitting), the companion
file's schema, the loaded robot, its solar panels, the registry of robots, and the URDF writers.

Reading order, and the import order: ``params`` → ``appendage`` → ``companion`` → ``robot`` → ``panels``,
``registry`` (no yourdfpy: the simulation imports these) → ``urdf``, ``multimode``, ``orbit`` (the writers,
with yourdfpy and lxml; only generators, fits and exports import them)."""
