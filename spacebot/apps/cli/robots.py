"""The ``spacebot robots`` command: list the named robots, describe them, export a composed URDF."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np


def _details(name: str) -> list[str]:
    from spacebot.dynamics import coupled_dynamics
    from spacebot.model.registry import get_robot, robot_entry

    robot = get_robot(name)
    q = robot.initial_configuration()
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(dyn.H_hat_f, np.diag(robot.stiffness))).real)
    modes = ", ".join(f"{math.sqrt(x) / (2 * math.pi):.3f}" for x in lam)
    rows = list(robot.task_rows)
    sigma = np.linalg.svd(dyn.J_gm[rows], compute_uv=False)
    lines = [
        f"    mass {robot.total_mass_kg:.2f} kg, nq {robot.model.nq}, nv {robot.model.nv}: "
        f"{robot.n_base} base + {robot.n_arm} arm + {robot.n_app} appendage joints",
        f"    end point {robot.end_point_frame!r}; task rows {rows}, σ_min(J_gm) {sigma.min():.3f} at the initial pose",
        f"    appendage modes, arm held, base free [Hz]: {modes}",
    ]
    panel_model = robot_entry(name).companion.notes.get("panel_model")
    if panel_model:  # written by the composer with the fitted chain
        fitted = ", ".join(f"{f:.4f}" for f in panel_model["chain_bending_frequencies_hz"])
        beam = ", ".join(f"{f:.4f}" for f in panel_model["beam_bending_frequencies_hz"])
        lines.append(f"    panel bending, fixed base [Hz]: chain {fitted} / beam FE {beam}")
    return lines


def run(args: argparse.Namespace) -> int:
    """List the robots (with --details their figures), or --export one's composed URDF."""
    from spacebot.model.registry import list_robots, robot_entry

    if args.export:
        from spacebot.model.orbit import COMPOSED, export_orbit

        entry = robot_entry(args.export)  # a clear error for unknown names
        params = COMPOSED.get(entry.urdf_path.stem)
        if params is None:
            from spacebot.errors import ParameterError

            raise ParameterError(f"{args.export!r} is not composed; its URDF is urdf/paper_robot.urdf")
        paths = export_orbit(params, args.out, "absolute" if args.absolute_meshes else "package")
        print("wrote " + ", ".join(str(p) for p in paths))
        return 0
    for entry in list_robots():
        print(f"{entry.name:12s} {entry.description}")
        if args.details:
            for line in _details(entry.name):
                print(line)
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot robots``."""
    p = sub.add_parser(
        "robots",
        help="list the robots --robot NAME can select",
        description="List the named robots. --details loads each one and prints its mass, sizes and modes; "
        "--export NAME writes the composed URDF and its companion file.",
    )
    p.add_argument("--details", action="store_true", help="load every robot and print its figures")
    p.add_argument("--export", metavar="NAME", default=None, help="write NAME's URDF and companion into --out")
    p.add_argument("--out", type=Path, default=Path("runs/urdf"), metavar="DIR", help="folder for --export")
    p.add_argument(
        "--absolute-meshes",
        action="store_true",
        help="write this installation's mesh paths instead of package://example-robot-data/... URIs",
    )
    p.set_defaults(func=run)
