"""``spacebot report``: a short report of a robot model (masses, K_f, the virtual joint's frequency, γ)."""

from __future__ import annotations

import argparse

from spacebot.apps.cli._options import add_robot_option, add_root_option, robot_name


def run(args: argparse.Namespace) -> int:
    """Print the robot and its report (:func:`spacebot.analysis.report.model_report`; for chains, what applies)."""
    from spacebot.analysis.report import model_report
    from spacebot.model.registry import get_robot

    robot = get_robot(robot_name(args) or "paper", root=args.root)
    print(robot)
    if robot.n_app == 1:
        print(model_report(robot))
        return 0
    # the report's beam figures are the paper's one-joint appendage; for chains print what applies
    from spacebot.dynamics import mode_frequency_hz, null_space_authority

    q0 = robot.initial_configuration()
    rows = robot.task_rows
    print(f"total mass                      {robot.total_mass_kg:.3f} kg")
    for joint, k, d in zip(robot.appendage_joints, robot.stiffness, robot.damping, strict=True):
        print(f"K_f, D_f {joint:22s} {k:.3f} N m/rad, {d:.3e} N m s/rad")
    print(f"lowest free-floating mode       {mode_frequency_hz(robot, q0):.4f} Hz (base free, arm held)")
    print(f"null-space authority γ          {null_space_authority(robot, q0, rows):.4f} for task rows {rows}")
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot report``."""
    p = sub.add_parser(
        "report",
        help="print a short report of the robot model",
        description="Print masses, K_f, the virtual joint's eigenfrequency and the null-space authority γ.",
    )
    add_robot_option(p, "paper")
    add_root_option(p, "free-flyer")
    p.set_defaults(func=run)
