"""What the commands print: the metrics in one set of units (mm, degrees, rad/s), their tables, the clearance,
and the plant and the law of a trial in words."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields

from tabulate import tabulate

from spacebot.analysis.clearance import Clearance
from spacebot.analysis.metrics import TrialMetrics, metric_ratio
from spacebot.errors import SpacebotError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig

# (unit shown, scale from SI) by the suffix of a metric's name; the first match wins.
_DISPLAY_UNITS: tuple[tuple[str, str, float], ...] = (
    ("_mps", "mm/s", 1e3),
    ("_radps", "rad/s", 1.0),
    ("_rad", "deg", 180.0 / math.pi),
    ("_m", "mm", 1e3),
    ("_j", "J", 1.0),
)
_DISPLAY_OVERRIDES: dict[str, tuple[str, float]] = {
    "estimator_delay_s": ("ms", 1e3),
    "duration_s": ("s", 1.0),
    "momentum_drift_linear_kgmps": ("kg m/s", 1.0),
    "momentum_drift_angular_kgm2ps": ("kg m²/s", 1.0),
}

NOT_TABULATED: frozenset[str] = frozenset({"duration_s"})
"""Metrics the tables leave out: the record's length (each trial's line says how long it ran)."""
NO_RATIO: frozenset[str] = frozenset(
    {
        "arm_rate_rms_after_radps",
        "joint_travel_after_rad",
        "estimator_rms_error_radps",
        "estimator_delay_s",
        "momentum_drift_linear_kgmps",
        "momentum_drift_angular_kgm2ps",
    }
)
"""Metrics whose ratio between two trials means nothing, left blank in the ratio columns: the arm's motion after
t_f (eq. 25 stops the arm there, so the ratio divides by sensor noise; the claims compare it with the rest trial
instead), the estimator's error and lag (eq. 19 runs the same in every trial, whether the law reads it or not)
and the momentum drift (the integrator's round-off)."""

UNDEFINED = "n/a"
"""How an undefined (NaN) metric, ratio or claim is shown in text."""
PAPER_LABELS: dict[str, str] = {"rigid": "(i) rigid", "simultaneous": "(ii) simultaneous"}
"""The paper's names of its two experiments (Sec. IV.C), by ``controller.kind``."""
REFERENCE_KIND = "rigid"
"""The controller the others are measured against: the ratio columns of :func:`metrics_table` divide by it."""


def display_unit(name: str) -> tuple[str, str, float]:
    """(label, unit, scale from SI) of the metric ``name`` as the commands print it: ``residual_tip_rms_m`` is
    ``("residual_tip_rms", "mm", 1000.0)``; lengths in mm, rates in mm/s and rad/s, angles in degrees."""
    if name in _DISPLAY_OVERRIDES:
        unit, scale = _DISPLAY_OVERRIDES[name]
        return name.rsplit("_", 1)[0], unit, scale
    for suffix, unit, scale in _DISPLAY_UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)], unit, scale
    return name, "", 1.0


def format_metric(value: float, spec: str = ".4g") -> str:
    """``value`` formatted with ``spec``, or "n/a" when it is undefined (NaN)."""
    return UNDEFINED if math.isnan(value) else format(value, spec)


def format_value(name: str, value_si: float, spec: str = ".3g") -> str:
    """The value (in SI) of the metric ``name`` in its printed unit (:func:`display_unit`): ``"0.262 mm"``."""
    _, unit, scale = display_unit(name)
    return f"{format_metric(value_si * scale, spec)} {unit}".rstrip()


def format_mm(value_m: float) -> str:
    """A length in SI as the commands print it: ``"0.262 mm"``, or ``"n/a mm"`` when undefined."""
    return f"{format_metric(value_m * 1e3, '.3g')} mm"


def trial_label(kind: str) -> str:
    """How a trial of ``controller.kind`` ``kind`` is named in tables: the paper's (i) and (ii), else the kind."""
    return PAPER_LABELS.get(kind, kind)


def short_label(kind: str) -> str:
    """The short name of a trial of ``controller.kind`` ``kind``: ``(i)``, ``(ii)``, or the kind."""
    return _short(trial_label(kind))


def _short(label: str) -> str:
    """The ratio columns' name of a trial: ``(ii)`` for ``(ii) simultaneous``, the label itself otherwise."""
    return label.split(" ", 1)[0] if label.startswith("(") else label


def metrics_table(metrics: Mapping[str, TrialMetrics], reference: str | None = None) -> str:
    """An aligned text table: a row per metric (but :data:`NOT_TABULATED`) in :func:`display_unit`'s units, a column
    per trial (the mapping's keys as headers, in its order), then, when ``reference`` is one of the keys, each other
    trial's ratio to it (``(ii)/(i)``), blank for the metrics of :data:`NO_RATIO`.

    An undefined (NaN) metric, and a ratio with one, reads "n/a"."""
    if not metrics:
        raise SpacebotError("metrics_table needs the metrics of at least one trial")
    labels = list(metrics)
    others = [k for k in labels if k != reference] if reference in metrics else []
    header = ("metric", *labels, *(f"{_short(k)}/{_short(str(reference))}" for k in others))
    rows: list[tuple[str, ...]] = []
    for f in fields(TrialMetrics):
        if f.name in NOT_TABULATED:
            continue
        label, unit, scale = display_unit(f.name)
        values = [getattr(metrics[k], f.name) for k in labels]
        ratios = [
            ""
            if f.name in NO_RATIO
            else format_metric(metric_ratio(getattr(metrics[k], f.name), getattr(metrics[str(reference)], f.name)))
            for k in others
        ]
        rows.append((f"{label} [{unit}]", *(format_metric(v * scale) for v in values), *ratios))
    return _aligned_table(header, rows)


def comparison_table(rigid: TrialMetrics, simultaneous: TrialMetrics) -> str:
    """:func:`metrics_table` of the paper's two experiments: (i) rigid, (ii) simultaneous and (ii)/(i) (Sec. IV.D)."""
    return metrics_table(
        {PAPER_LABELS["rigid"]: rigid, PAPER_LABELS["simultaneous"]: simultaneous}, PAPER_LABELS["rigid"]
    )


def _aligned_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    """``header``, a rule and ``rows`` as text columns: the first left-aligned, the others right-aligned."""
    align = ("left", *("right",) * (len(header) - 1))
    return str(tabulate(rows, headers=header, colalign=align, disable_numparse=True, tablefmt="simple"))


def clearance_line(clearances: Mapping[str, Clearance]) -> str:
    """The smallest clearance between the bodies that must not touch over the trials ``{label: clearance}``, in one
    line: where, when and in which trial, then the other trials' smallest, and whether any body penetrates another."""
    if not clearances:
        raise SpacebotError("clearance_line needs the clearance of at least one trial")
    worst = min(clearances, key=lambda k: clearances[k].min_clearance_m)
    c = clearances[worst]
    line = f"min clearance {c.min_clearance_m * 1e3:.2f} mm: {' - '.join(c.pair)} in {worst} at t = {c.t_s:.2f} s"
    others = [f"{k} {clearances[k].min_clearance_m * 1e3:.2f}" for k in clearances if k != worst]
    if others:
        line += f" ({', '.join(others)} mm)"
    penetrating = [k for k, v in clearances.items() if v.penetrating]
    return line + (
        f"; a body penetrates another in {', '.join(penetrating)}" if penetrating else "; no body penetrates another"
    )


def _joints(n: int) -> str:
    return f"{n} virtual joint{'s' if n != 1 else ''}"


def law_description(config: TrialConfig) -> str:
    """The control law of a trial in words, e.g. ``eq. (18), authority null space (gated), eq. (17) on the
    previous command, φ̇_f from eq. (19) at 2 Hz``."""
    c = config.controller
    if c.kind in ("rigid", "shaped"):
        law = "eq. (25) on the rigid model" + (f", the quintic {c.shaper.upper()}-shaped" if c.kind == "shaped" else "")
    else:
        if c.kind == "suppression":
            law = "eq. (17) alone"
        elif c.kind == "reactionless":
            law = "reaction null space (ref. [6]) during the move, then eq. (18)"
        else:
            law = "eq. (18)"
        if c.kind != "suppression":
            if c.null_space == "authority":
                gate = ", gated" if c.authority_gate_radps > 0.0 else ""
                law += f", authority null space (k_a = {c.authority_gain_radps2:g}{gate})"
            else:
                law += ", the paper's null space"
        reference = "the previous command" if c.rate_reference == "command" else "the measured rate"
        law += f", eq. (17) on {reference}, D_c = {c.D_c:g}, D_q = {c.D_q:g}"
        if c.feedback == "true":
            law += ", the true φ̇_f"
        elif config.estimator.kind == "observer":
            law += ", φ̇_f from the modal observer"
        else:
            law += f", φ̇_f from eq. (19) at {config.estimator.cutoff_hz:g} Hz"
    if c.position_gain_per_s > 0.0:
        law += f", end-point position feedback K_p = {c.position_gain_per_s:g} /s"
    return law


def experiment_description(config: TrialConfig, robot: SpaceRobot, law: str = "law") -> str:
    """On which plant a trial runs and under which law, in one line: the plant's appendage, the servo, the
    sensors, the controller's model (``robot``: the robot the controller and the estimator use) and, after
    ``law``, :func:`law_description`, e.g. ``plant: beam (N = 4 virtual joints, ζ = 0.5 %), servo velocity-loop
    20 Hz, sensors lab; control model: 1 virtual joint; law: eq. (18), ...``."""
    model = _joints(robot.n_app)
    if config.plant.appendage == "beam":
        ratio = config.plant.beam_damping_ratio
        zeta = f"{100 * ratio:g} %" if isinstance(ratio, float) else "/".join(f"{100 * z:g}" for z in ratio) + " %"
        plant = f"beam (N = {config.plant.beam_joints} virtual joints, ζ = {zeta})"
    else:
        plant = f"the control model ({model})"
    servo: str = config.servo.model
    if servo == "lag":
        servo = f"lag {config.servo.time_constant_s * 1e3:g} ms"
    elif servo == "velocity-loop":
        servo = f"velocity-loop {config.servo.bandwidth_hz:g} Hz"
    return (
        f"plant: {plant}, servo {servo}, sensors {config.sensors.preset}; control model: {model}; "
        f"{law}: {law_description(config)}"
    )
