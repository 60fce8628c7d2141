"""What the commands print: the metrics in one set of units (mm, degrees, rad/s), their tables, and the plant
and the law of a trial in words."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields

from tabulate import tabulate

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


def _display(name: str) -> tuple[str, str, float]:
    """(row label, unit, scale) of a metric in the comparison table."""
    if name in _DISPLAY_OVERRIDES:
        unit, scale = _DISPLAY_OVERRIDES[name]
        return name.rsplit("_", 1)[0], unit, scale
    for suffix, unit, scale in _DISPLAY_UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)], unit, scale
    return name, "", 1.0


UNDEFINED = "n/a"
"""How an undefined (NaN) metric, ratio or claim is shown in text."""


def format_metric(value: float, spec: str = ".4g") -> str:
    """``value`` formatted with ``spec``, or "n/a" when it is undefined (NaN)."""
    return UNDEFINED if math.isnan(value) else format(value, spec)


def _fmt(value: float) -> str:
    return format_metric(value)


def comparison_table(rigid: TrialMetrics, simultaneous: TrialMetrics) -> str:
    """An aligned text table of every metric: (i) rigid, (ii) simultaneous, and (ii)/(i) (Sec. IV.D).

    An undefined (NaN) metric, and a ratio with one, reads "n/a"."""
    header = ("metric", "(i) rigid", "(ii) simultaneous", "(ii)/(i)")
    rows = []
    for f in fields(TrialMetrics):
        label, unit, scale = _display(f.name)
        a, b = getattr(rigid, f.name), getattr(simultaneous, f.name)
        rows.append((f"{label} [{unit}]", _fmt(a * scale), _fmt(b * scale), _fmt(metric_ratio(b, a))))
    return _aligned_table(header, rows)


def _aligned_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    """``header``, a rule and ``rows`` as text columns: the first left-aligned, the others right-aligned."""
    align = ("left", *("right",) * (len(header) - 1))
    return str(tabulate(rows, headers=header, colalign=align, disable_numparse=True, tablefmt="simple"))


REFERENCE_KIND = "rigid"
"""The controller the others are measured against in :func:`controllers_table`."""


def controllers_table(metrics_by_kind: Mapping[str, TrialMetrics], reference: str = REFERENCE_KIND) -> str:
    """An aligned text table of every metric (rows) for each controller (columns, in the mapping's order),
    then each other controller's ratio to ``reference`` (``KIND/rigid``) when ``reference`` was run.

    An undefined (NaN) metric, and a ratio with one, reads "n/a"."""
    if not metrics_by_kind:
        raise SpacebotError("controllers_table needs the metrics of at least one controller")
    kinds = list(metrics_by_kind)
    others = [k for k in kinds if k != reference] if reference in metrics_by_kind else []
    header = ("metric", *kinds, *(f"{k}/{reference}" for k in others))
    rows: list[tuple[str, ...]] = []
    for f in fields(TrialMetrics):
        label, unit, scale = _display(f.name)
        values = [getattr(metrics_by_kind[k], f.name) for k in kinds]
        ratios = [
            metric_ratio(getattr(metrics_by_kind[k], f.name), getattr(metrics_by_kind[reference], f.name))
            for k in others
        ]
        rows.append((f"{label} [{unit}]", *(_fmt(v * scale) for v in values), *(_fmt(r) for r in ratios)))
    return _aligned_table(header, rows)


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


def format_mm(value_m: float) -> str:
    """A length in SI as the commands print it: ``"0.262 mm"``, or ``"n/a mm"`` when undefined."""
    return f"{format_metric(value_m * 1e3, '.3g')} mm"
