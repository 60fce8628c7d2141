"""Parameter sweeps and Monte Carlo campaigns: many trials, run as Dask tasks, into one results table.

A sweep spec (TOML) names a base trial config, grid axes and random axes over any config field, and
the metrics of :class:`spacebot.analysis.metrics.TrialMetrics` to keep::

    name = "gains"
    base_config = "paper.toml"             # optional, relative to the spec file
    metrics = ["residual_tip_rms_m", "goal_max_distance_after_m"]
    keep_logs = false                      # true: one .npz per trial under DIR/logs/

    [base]                                 # optional: config keys set on top of base_config
    sensors.preset = "lab"

    [grid]                                 # the Cartesian product of these lists
    controller.D_c = [0.5, 1, 2, 5]
    estimator.cutoff_hz = [2, 5, 10]

    [random]                               # Monte Carlo axes, drawn once from `seed`
    seed = 1
    samples = 20                           # joint draws of the uniform / normal / choice axes
    sensors.seed = {random = 4}            # 4 distinct random seeds, crossed with everything
    model_error.stiffness = {uniform = [-0.2, 0.2]}
    model_error.base_inertia = {normal = [0.0, 0.05], clip = [-0.2, 0.2]}
    servo.model = {choice = ["ideal", "lag"]}

    [plot]                                 # optional: the picture `spacebot sweep` draws
    x = "controller.D_c"
    y = "estimator.cutoff_hz"
    metric = "residual_tip_rms_m"

The trials are grid × seeds × samples: every grid point sees the same random draws (common random
numbers), so differences across the grid are not sampling noise. Each random axis draws from its own
stream (the sampler ``seed`` and the axis name), so adding an axis leaves the others' draws unchanged.
Everything is validated before anything runs; errors name the spec entry and the config field.

Each trial is a Dask task, a pure function of its config (so Dask may rerun it on another worker);
results land in ``DIR/results/part-*.parquet`` as they finish (Ctrl-C and SIGTERM write the rows finished so
far), keyed by :func:`trial_hash` — the config, the bytes of the robot's URDF and companion file, spacebot's
version and a hash of its installed sources (any code change reruns the trials) — and are consolidated into ``DIR/results.parquet`` at the end. A rerun of the same spec
into the same DIR skips finished trials; one DIR holds one spec (another is refused, or set aside with
``force``); a file of DIR that cannot be read is skipped with a :class:`SweepWarning` and its trials rerun.

The package reads as the data flow: :mod:`~spacebot.analysis.sweep.spec` (the spec and its trials; its
entries read by :mod:`~spacebot.analysis.sweep.parse`, its axes in :mod:`~spacebot.analysis.sweep.axes`) →
:mod:`~spacebot.analysis.sweep.runner` (Dask tasks, :mod:`~spacebot.analysis.sweep._worker` on each worker,
:mod:`~spacebot.analysis.sweep._cluster` for the cluster) → :mod:`~spacebot.analysis.sweep.store` (the
results table) → :mod:`~spacebot.analysis.sweep.plot` (the pictures).
"""

from spacebot.analysis.sweep._worker import STATUS_FAILED, STATUS_OK, STATUS_UNDEFINED, run_trial_task
from spacebot.analysis.sweep.plot import LOG_SPAN, plot_path, sweep_plot
from spacebot.analysis.sweep.runner import claim_folder, default_out, run_sweep
from spacebot.analysis.sweep.spec import (
    DISTRIBUTIONS,
    MAX_TRIALS,
    METRIC_NAMES,
    SEED_LIMIT,
    GridAxis,
    PlotSpec,
    RandomAxis,
    SweepPoint,
    SweepSpec,
    as_spec,
    config_value,
    load_spec,
    parse_spec,
    robot_fingerprint,
    trial_hash,
)
from spacebot.analysis.sweep.store import META_COLUMNS, RESULTS_FILE, PartWriter, SweepWarning, read_results

__all__ = [
    "DISTRIBUTIONS",
    "LOG_SPAN",
    "MAX_TRIALS",
    "META_COLUMNS",
    "METRIC_NAMES",
    "RESULTS_FILE",
    "SEED_LIMIT",
    "STATUS_FAILED",
    "STATUS_OK",
    "STATUS_UNDEFINED",
    "GridAxis",
    "PartWriter",
    "PlotSpec",
    "RandomAxis",
    "SweepPoint",
    "SweepSpec",
    "SweepWarning",
    "as_spec",
    "claim_folder",
    "config_value",
    "default_out",
    "load_spec",
    "parse_spec",
    "plot_path",
    "read_results",
    "robot_fingerprint",
    "run_sweep",
    "run_trial_task",
    "sweep_plot",
    "trial_hash",
]
