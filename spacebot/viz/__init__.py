"""Viewing: MeshCat views of trials — live while a trial runs, replays of saved logs, offline HTML animations.

The modules, in the order data reaches the browser: :mod:`~spacebot.viz.model` (the robot as Pinocchio
model and URDF visuals, from a trial's URDF text) → :mod:`~spacebot.viz.server` (the MeshCat server
process, :mod:`~spacebot.viz._meshcat_server` run as a script, and the connection to it) →
:mod:`~spacebot.viz.scene` (robots side by side with path, trail, goal and label; the camera) →
:mod:`~spacebot.viz.live` (fed by a running trial, paced by :mod:`~spacebot.viz.pacing`) →
:mod:`~spacebot.viz.replay` (saved trials) → :mod:`~spacebot.viz.html` (a self-contained animation).
Nothing of the core imports this package. Import names from the modules (``from spacebot.viz.live import
LiveViewer``): this file imports none of them, so that ``spacebot.viz.errors`` costs no MeshCat.
"""
