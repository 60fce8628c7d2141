"""``spacebot view``: saved trials replayed in the browser, or written as an offline HTML animation."""

from __future__ import annotations

import argparse
from pathlib import Path

from spacebot.apps.cli._options import add_urdf_option, add_view_options
from spacebot.apps.cli._run import viewer_warnings, warn_about_host
from spacebot.run_folder import check_output_folder


def run(args: argparse.Namespace) -> int:
    """Replay the logs in a MeshCat viewer (until they end, or Ctrl-C with --loop), or write --html."""
    from spacebot.sim.trial import load_trial
    from spacebot.viz.html import EXPORT_RATE_HZ, export_html
    from spacebot.viz.replay import replay, replay_viewer
    from spacebot.viz.server import wait_for_browser

    if args.html is not None:
        check_output_folder(args.html.parent, [args.html.name], option="--html")
    trials = [load_trial(path) for path in args.logs]
    if args.html is not None:
        path = export_html(trials, args.html, urdf=args.urdf, repetitions=1000 if args.loop else 1)
        duration = max(float(tr.t[-1]) for tr in trials)
        print(
            f"wrote {path} ({duration:g} s at {EXPORT_RATE_HZ:g} frames/s, {path.stat().st_size / 1e6:.1f} MB): "
            f"open it in a browser, offline; play/pause and the time slider are under Animations; "
            f"{path.name}#t=2.5 opens it paused at t = 2.5 s"
        )
        return 0
    warn_about_host(args)
    with viewer_warnings():
        viewer = replay_viewer(trials, urdf=args.urdf, host=args.host, port=args.port)
        try:
            print(viewer.address.describe(), flush=True)
            if args.open:
                import webbrowser

                webbrowser.open(viewer.url, new=2)
            print("waiting for a browser to connect (Ctrl-C to quit) ...", flush=True)
            wait_for_browser(viewer.address, None)
            frames = replay(viewer, trials, speed=args.speed, loop=args.loop)
            print(f"replayed {frames} frames")
        finally:
            viewer.close()
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot view``."""
    p = sub.add_parser(
        "view",
        help="replay saved trials in the browser, or write them as an offline HTML animation",
        description="Replay trial logs (.npz) in a MeshCat viewer, side by side when several are given, "
        "or with --html write a self-contained HTML animation (play/pause, time slider) that opens offline. "
        "The robot is drawn from the URDF the trial was simulated with (kept in the log).",
    )
    p.add_argument("logs", nargs="+", type=Path, metavar="LOG.npz", help="trial log(s), e.g. runs/compare/rigid.npz")
    p.add_argument("--loop", action="store_true", help="replay until Ctrl-C (with --html: the animation repeats)")
    p.add_argument(
        "--html", type=Path, default=None, metavar="OUT.html", help="write an offline HTML animation instead"
    )
    add_urdf_option(p, "check that the logs come from its robot, and draw them with it (default: the logs' own)")
    add_view_options(p, live=False)
    p.set_defaults(func=run)
