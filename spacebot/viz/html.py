"""The HTML export: a self-contained file that plays the trials offline (MeshCat's animation and static HTML)
with play/pause and a time slider; ``OUT.html#t=2.5`` opens it paused at t = 2.5 s."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

with warnings.catch_warnings():  # meshcat 0.3.2's server module warns with pyzmq >= 17
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.animation

from spacebot.files import write_text_atomic
from spacebot.sim.trial import Trial
from spacebot.viz.errors import ViewerError
from spacebot.viz.replay import frame_indices, node_names, replay_viewer, trial_style
from spacebot.viz.scene import line
from spacebot.viz.server import DEFAULT_HOST, DEFAULT_PORT, MeshcatServer

EXPORT_RATE_HZ = 30.0
"""Frames per second of the HTML animation (the 500 Hz log is subsampled)."""
TRAIL_SEGMENT_S = 0.1
"""In the HTML animation the trail grows by one segment per this much time."""

_HTML_HOOK = """
<script>
// spacebot: open the animation controls; "#t=2.5" in the address shows the animation paused at t = 2.5 s.
(function () {
  function whenLoaded(f) {
    if (viewer.animator.actions.length > 0) { f(); } else { setTimeout(function () { whenLoaded(f); }, 50); }
  }
  function seekFromHash() {
    var m = /t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!m) { return; }
    var t = parseFloat(m[1]);
    var a = viewer.animator;
    a.play(); a.pause(); a.seek(t); a.display_progress(t);
    requestAnimationFrame(function () { requestAnimationFrame(function () { window.spacebotShown = t; }); });
  }
  whenLoaded(function () {
    viewer.gui.open();
    var scene = viewer.gui.__folders["Scene"];
    if (scene) { scene.close(); }
    window.spacebotDuration = viewer.animator.duration;
    seekFromHash();
  });
  window.addEventListener("hashchange", function () { whenLoaded(seekFromHash); });
  document.title = "__TITLE__";
})();
</script>
"""


def export_html(
    trials: Sequence[Trial],
    path: str | Path,
    *,
    rate_hz: float = EXPORT_RATE_HZ,
    urdf: str | Path | None = None,
    autoplay: bool = True,
    repetitions: int = 1,
    server: MeshcatServer | None = None,
) -> Path:
    """Write a self-contained HTML animation of ``trials`` (side by side) to ``path``.

    The log is subsampled to ``rate_hz`` frames per second; the animation's clock is the trial's.
    The file embeds MeshCat's viewer and plays offline (play/pause and a time slider in the
    "Animations" panel); ``path#t=2.5`` opens it paused at t = 2.5 s. The trail grows in steps of
    :data:`TRAIL_SEGMENT_S`. Needs a MeshCat server for the page (``server``, or one started on a
    free port of 127.0.0.1 and stopped afterwards).
    """
    if not trials:
        raise ViewerError("export_html needs at least one trial")
    path = Path(path)
    own = server is None
    server = server or MeshcatServer(DEFAULT_HOST, DEFAULT_PORT + 100)
    try:
        viewer = replay_viewer(trials, urdf=urdf, server=server)
        names = node_names(trials)
        anim = meshcat.animation.Animation(default_framerate=rate_hz)
        t_end = max(float(tr.t[-1]) for tr in trials)
        n_frames = math.floor(t_end * rate_hz + 1e-9) + 1
        per_segment = max(1, round(TRAIL_SEGMENT_S * rate_hz))
        for name, trial in zip(names, trials, strict=True):
            view = viewer.view(name)
            idx = frame_indices(trial.t, rate_hz)
            frames = np.clip(np.round((trial.t[idx] - trial.t[0]) * rate_hz).astype(int), 0, n_frames - 1)
            live = view.viz.viewer
            points = np.empty((len(idx), 3))
            for j, (k, f) in enumerate(zip(idx, frames, strict=True)):
                view.viz.viewer = anim.at_frame(viewer.vis, int(f))
                view.viz.display(trial.q[k])
                points[j] = view.end_point()
            view.viz.viewer = live
            view.viz.display(trial.q[idx[0]])
            for s, start in enumerate(range(0, len(idx) - 1, per_segment)):
                stop = min(start + per_segment, len(idx) - 1)
                node = f"{name}/trail/{s:04d}"
                viewer.vis[node].set_object(line(points[start : stop + 1], view.style.trail_colour))
                with anim.at_frame(viewer.vis, 0) as frame:
                    frame[node].set_property("visible", "boolean", False)
                with anim.at_frame(viewer.vis, int(frames[stop])) as frame:
                    frame[node].set_property("visible", "boolean", True)
        viewer.vis.set_animation(anim, play=autoplay, repetitions=repetitions)
        html = viewer.vis.static_html()
        viewer.close(stop_server=False)
    finally:
        if own:
            server.close()
    title = "spacebot: " + " vs. ".join(
        style.label for style in (trial_style(t, n) for t, n in zip(trials, names, strict=True))
    )
    hook = _HTML_HOOK.replace("__TITLE__", title.replace('"', "'"))
    if "</body>" not in html:
        raise ViewerError("MeshCat's static HTML has no </body>; cannot add the controls")
    html = html.replace("</body>", hook + "</body>", 1)
    return write_text_atomic(path, html)
