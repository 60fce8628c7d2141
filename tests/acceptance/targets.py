"""The project's acceptance bars (beside the paper's claims, which the package judges): the targets of the default and
the idealised experiment and of the baselines (``spacebot compare --controllers``), and the verdict of one paper
experiment, every claim and target judged. The acceptance tests hold the experiments to them, and
``scripts/seed_pass.py`` counts how often they hold over sensor seeds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from spacebot.analysis.claims import ClaimResult, claim_results
from spacebot.analysis.clearance import Clearance, trial_clearance
from spacebot.analysis.formatting import REFERENCE_KIND, format_metric, format_mm
from spacebot.analysis.metrics import TrialMetrics, ended_before_t_f, metric_ratio, trial_metrics
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig
from spacebot.sim.trial import Trial


@dataclass(frozen=True)
class Target:
    """A bar the default experiment must clear (a design target, beside the paper's claims).

    Attributes:
        name: the target's name (``residual_tip_vibration`` …).
        metric: the :class:`TrialMetrics` field it reads, or ``"penetration"`` (the clearance check).
        bound: the bar: (ii)/(i) ≤ bound (``ratio``), or (ii)'s metric ≤ bound in SI units.
        ratio: whether the figure is (ii)/(i) (True) or (ii)'s own value (False).
    """

    name: str
    metric: str
    bound: float
    ratio: bool = True


@dataclass(frozen=True)
class TargetResult:
    """A :class:`Target` judged: ``holds`` True / False, None when its figure is undefined; ``figure`` as printed."""

    name: str
    holds: bool | None
    figure: str
    value: float
    bound: float


PENETRATION = "penetration"
"""The :attr:`Target.metric` of "no body penetrates another" (judged on the trials' clearances)."""

_COMMON_TARGETS = (
    Target("base_attitude_oscillation", "base_attitude_oscillation_rad", 0.5),
    Target("velocity_error_after_t_f", "velocity_rms_error_after_mps", 0.8),
    Target("goal_within_1_mm_after_t_f", "goal_max_distance_after_m", 1e-3, ratio=False),
    Target("no_penetration", PENETRATION, 0.0, ratio=False),
)
DEFAULT_TARGETS: tuple[Target, ...] = (Target("residual_tip_vibration", "residual_tip_rms_m", 0.3), *_COMMON_TARGETS)
"""The targets of the default experiment (beam plant, realistic servo, lab sensors): residual tip vibration
(ii)/(i) ≤ 0.3, base-attitude oscillation ≤ 0.5, velocity error after t_f ≤ 0.8, (ii) within 1 mm of the goal
after t_f, no penetration."""
IDEAL_TARGETS: tuple[Target, ...] = (Target("residual_tip_vibration", "residual_tip_rms_m", 0.05), *_COMMON_TARGETS)
"""The targets of the idealised experiment (``--ideal``: plant = model, ideal servo and sensors): the tip's
bar is (ii)/(i) ≤ 0.05, the others as in :data:`DEFAULT_TARGETS`."""


def evaluate_targets(
    targets: tuple[Target, ...],
    rigid: TrialMetrics,
    simultaneous: TrialMetrics,
    *,
    penetrating: bool | None = None,
    min_clearance_m: float = math.nan,
) -> tuple[TargetResult, ...]:
    """Each target judged on (i) and (ii); ``penetrating``: whether a body penetrates another in either
    trial (None: not checked, the target is n/a), ``min_clearance_m`` the smallest clearance, shown.
    A trial that ended before t_f makes every target n/a, as it does the claims."""
    short = ended_before_t_f(rigid) or ended_before_t_f(simultaneous)
    results = []
    for target in targets:
        if target.metric == PENETRATION:
            value = min_clearance_m
            holds = None if penetrating is None else not penetrating
            figure = f"min clearance {format_mm(value)}, {'penetrates' if penetrating else 'no penetration'}"
        elif target.ratio:
            value = metric_ratio(getattr(simultaneous, target.metric), getattr(rigid, target.metric))
            holds = None if math.isnan(value) or short else bool(value <= target.bound)
            figure = f"(ii)/(i) = {format_metric(value, '.3g')} ≤ {target.bound:g}"
        else:
            value = getattr(simultaneous, target.metric)
            holds = None if math.isnan(value) or short else bool(value <= target.bound)
            figure = f"(ii) {format_mm(value)} ≤ {format_mm(target.bound)}"
        results.append(TargetResult(target.name, holds, figure, float(value), target.bound))
    return tuple(results)


EVERY_CONTROLLER = "every"
"""The :attr:`BaselineTarget.kind` of a target that every controller run must clear."""


@dataclass(frozen=True)
class BaselineTarget:
    """A bar of the baseline comparison (``spacebot compare --controllers``) on the default experiment.

    Attributes:
        name: the target's name (``reactionless_tip_during_move`` …).
        kind: the controller judged (a ``controller.kind``), or :data:`EVERY_CONTROLLER`.
        metric: the :class:`TrialMetrics` field it reads.
        bound: the bar: ``kind``'s metric / ``reference``'s ≤ bound, or ``kind``'s metric ≤ bound (SI units).
        reference: the controller of the ratio's denominator; None: the bar is on the metric itself.
        needs_position_gain: the target applies only when the end-point position gain K_p
            (``controller.position_gain_per_s``) is > 0; otherwise it is n/a.
        exempt: controllers a :data:`EVERY_CONTROLLER` target leaves out (suppression alone, eq. 17, has no
            end-point task).
    """

    name: str
    kind: str
    metric: str
    bound: float
    reference: str | None = REFERENCE_KIND
    needs_position_gain: bool = False
    exempt: tuple[str, ...] = ()


BASELINE_TARGETS: tuple[BaselineTarget, ...] = (
    BaselineTarget("reactionless_tip_during_move", "reactionless", "tip_rms_during_move_m", 0.6),
    BaselineTarget("shaped_residual_vibration", "shaped", "residual_tip_rms_m", 0.5),
    BaselineTarget(
        "every_controller_ends_within_5_mm",
        EVERY_CONTROLLER,
        "final_goal_error_m",
        5e-3,
        reference=None,
        exempt=("suppression",),
    ),
    BaselineTarget(
        "simultaneous_holds_goal_with_K_p",
        "simultaneous",
        "goal_max_distance_last_2s_m",
        2e-4,
        reference=None,
        needs_position_gain=True,
    ),
    BaselineTarget(
        "simultaneous_residual_with_K_p", "simultaneous", "residual_tip_rms_m", 0.3, needs_position_gain=True
    ),
)
"""The baselines' targets on the default experiment: the reactionless law keeps the RMS tip
deflection during the move (0 to t_f + 0.5 s) ≤ 0.6× the rigid law's; shaping leaves ≤ 0.5× the rigid law's
residual vibration; every controller with an end-point task ends within 5 mm of the goal; with an end-point position gain K_p > 0,
(ii) stays within 0.2 mm of the goal over the last 2 s and its residual tip vibration ≤ 0.3× (i)'s (one target
judged as two lines)."""


def config_position_gain_per_s(config: TrialConfig | None) -> float:
    """The end-point position gain K_p of ``config`` (``controller.position_gain_per_s``) [1/s]; 0 when there is
    no config (a log without one)."""
    return 0.0 if config is None else float(config.controller.position_gain_per_s)


def evaluate_baseline_targets(
    metrics_by_kind: Mapping[str, TrialMetrics],
    *,
    position_gain_per_s: float = 0.0,
    targets: Sequence[BaselineTarget] = BASELINE_TARGETS,
) -> tuple[TargetResult, ...]:
    """Each of ``targets`` judged on the controllers run (``{controller.kind: metrics}``).

    A target is n/a (``holds`` None) when a controller it reads was not run, when a metric it reads is
    undefined, when a trial it reads ended before t_f, or (``needs_position_gain``) when K_p
    (``position_gain_per_s``, :func:`config_position_gain_per_s` of the trials' config) is not > 0.
    """
    results = []
    for target in targets:
        if target.kind == EVERY_CONTROLLER:
            kinds = [k for k in metrics_by_kind if k not in target.exempt]
        else:
            kinds = [target.kind]
        needed = [*kinds, *([target.reference] if target.reference is not None else [])]
        missing = [k for k in needed if k not in metrics_by_kind]
        if target.needs_position_gain and not position_gain_per_s > 0:
            results.append(
                TargetResult(
                    target.name,
                    None,
                    f"n/a: K_p = controller.position_gain_per_s = {position_gain_per_s:g} /s (applies with K_p > 0)",
                    math.nan,
                    target.bound,
                )
            )
            continue
        if missing or not kinds:
            why = f"n/a: {', '.join(missing)} not run" if missing else "n/a: no controller it judges was run"
            results.append(TargetResult(target.name, None, why, math.nan, target.bound))
            continue
        short = any(ended_before_t_f(metrics_by_kind[k]) for k in needed)
        gain = f" (K_p = {position_gain_per_s:g} /s)" if target.needs_position_gain else ""
        if target.reference is not None:
            ref = target.reference
            (kind,) = kinds
            value = metric_ratio(
                getattr(metrics_by_kind[kind], target.metric), getattr(metrics_by_kind[ref], target.metric)
            )
            figure = f"{kind}/{ref} = {format_metric(value, '.3g')} ≤ {target.bound:g}{gain}"
        else:
            values = {k: getattr(metrics_by_kind[k], target.metric) for k in kinds}
            worst = max(kinds, key=lambda k: -math.inf if math.isnan(values[k]) else values[k])
            value = math.nan if any(math.isnan(v) for v in values.values()) else values[worst]
            who = f"worst {worst}" if len(kinds) > 1 else worst
            figure = f"{who} {format_mm(value)} ≤ {format_mm(target.bound)}{gain}"
        holds = None if math.isnan(value) or short else bool(value <= target.bound)
        if short:
            figure = f"n/a: a trial ends before t_f; {figure}"
        results.append(TargetResult(target.name, holds, figure, float(value), target.bound))
    return tuple(results)


KINDS = ("rigid", "simultaneous")
"""The two experiments of the paper, (i) and (ii), by ``controller.kind``."""


@dataclass(frozen=True)
class Verdict:
    """One experiment's figures and judgements.

    Attributes:
        metrics: of ``rigid``, ``simultaneous`` and ``rest``.
        clearances: of ``rigid`` and ``simultaneous``, with their plants' geometry.
        claims: the claims of Sec. IV.D.
        targets: the targets judged.
    """

    metrics: Mapping[str, TrialMetrics]
    clearances: Mapping[str, Clearance]
    claims: tuple[ClaimResult, ...]
    targets: tuple[TargetResult, ...]

    @property
    def passed(self) -> bool:
        """Every claim and every target holds (one that cannot be judged does not)."""
        return all(c.holds is True for c in self.claims) and all(t.holds is True for t in self.targets)

    def failed(self) -> tuple[str, ...]:
        """The names of the claims and targets that do not hold (or cannot be judged)."""
        claims = [c.name for c in self.claims if c.holds is not True]
        return (*claims, *(t.name for t in self.targets if t.holds is not True))


def experiment_verdict(
    trials: Mapping[str, Trial],
    rest: Trial,
    plants: Mapping[str, SpaceRobot],
    targets: tuple[Target, ...] = DEFAULT_TARGETS,
) -> Verdict:
    """The verdict of (i) and (ii) (``trials`` by kind, run on ``plants``, the plants' robots) and the rest trial:
    the paper's claims, and ``targets`` with the bodies' clearance (a penetrating trial fails ``no_penetration``)."""
    metrics = {kind: trial_metrics(trials[kind]) for kind in KINDS}
    metrics["rest"] = trial_metrics(rest)
    claims = claim_results(metrics["rigid"], metrics["simultaneous"], metrics["rest"])
    clearances = {kind: trial_clearance(trials[kind], plants[kind]) for kind in KINDS}
    penetrating = any(c.penetrating for c in clearances.values())
    min_clearance_m = min(c.min_clearance_m for c in clearances.values())
    judged = evaluate_targets(
        targets, metrics["rigid"], metrics["simultaneous"], penetrating=penetrating, min_clearance_m=min_clearance_m
    )
    return Verdict(metrics, clearances, claims, judged)
