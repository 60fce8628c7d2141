"""The gain map of eq. (18), with its targets: D_c × D_q × sensor seeds for both null spaces.

Runs the sweep of ``spacebot/examples/gain_map.toml`` (72 trials of the default experiment: the beam plant, the
velocity-loop servo, the lab sensors; resumed where an earlier run into the same folder stopped), runs (i),
the rigid law, once per seed, and prints per null space the map of the mean residual tip vibration (ii)/(i),
of the smallest null-space authority γ after t_f and of the largest distance from the goal after t_f
(:mod:`spacebot.analysis.gain_map`), then the targets over D_c ∈ {2.5, 5, 10} × D_q ∈ {0.5, 1, 2}: tip ratio
≤ 0.3 in every cell, γ after t_f ≥ 0.005, goal within 1 mm after t_f. The authority-aware null space is the one
the targets are for; eq. (18)'s own null space (``paper``) is judged alongside as the baseline. Writes
DIR/gain_map.png (the tip and γ maps).

    python scripts/gain_map.py                       # into runs/sweep/gain_map
    python scripts/gain_map.py --out runs/gm --workers 1
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot.analysis.claims import format_claim
from spacebot.analysis.gain_map import gain_map_figure, gain_map_targets, gain_maps, rigid_tip_by_seed
from spacebot.analysis.plots import save_figure
from spacebot.analysis.sweep import default_out, load_spec, run_sweep
from spacebot.apps.arg_types import whole_number
from spacebot.apps.command import run_command
from spacebot.examples import EXAMPLES
from spacebot.run_folder import check_output_folder
from spacebot.sim.config import robot_config

PROG = "gain_map"
"""The script's name in its error lines."""
SPEC = EXAMPLES / "gain_map.toml"
FIGURE = "gain_map.png"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=None, metavar="DIR", help="results folder (default: the sweep's)")
    parser.add_argument(
        "--workers",
        type=whole_number(1, "a whole number of worker processes"),
        default=None,
        help="local worker processes (default: cores)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    spec = load_spec(SPEC)
    out = Path(args.out or default_out(spec))
    check_output_folder(out, [FIGURE])  # the sweep checks the rest of the folder before its first trial
    results = run_sweep(spec, out, workers=args.workers, progress=not args.quiet)
    failed = results[results["status"] != "ok"]
    if len(failed):
        print(f"{len(failed)} trial(s) did not finish: {failed['error'].tolist()}")
    rigid_tip = rigid_tip_by_seed(robot_config("paper"), results["sensors.seed"])
    print(f"(i) residual tip RMS per seed [mm]: {', '.join(f'{1e3 * v:.3g}' for v in rigid_tip.values())}")
    maps = gain_maps(results, rigid_tip)
    titles = {
        "tip": "mean tip (ii)/(i)",
        "gamma": "smallest γ after t_f",
        "goal_mm": "largest goal distance after t_f [mm]",
    }
    for null_space in maps["tip"].index.get_level_values(0).unique():
        print(f"\n== null space {null_space}: rows D_c [N m s/rad], columns D_q [1/s]")
        for key, title in titles.items():
            print(f"{title}:\n{maps[key].loc[null_space].rename_axis(index=None, columns=None).round(4).to_string()}")
        for target in gain_map_targets(maps, null_space):
            print(format_claim(target))
    path = save_figure(gain_map_figure(maps), out / FIGURE)
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
