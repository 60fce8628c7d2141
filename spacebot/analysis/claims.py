"""The paper's claims (Sec. IV.D, Fig. 9) judged on the metrics of (i), (ii) and the rest trial, with their bars.

A "smaller" claim is (ii)/(i) ≤ :data:`CLAIM_RATIO_MARGIN`, a "halved" one ≤ :data:`CLAIM_HALVED_RATIO`; "the
arm keeps moving after t_f" is judged against a rest trial (:func:`rest_trial_config`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Protocol

from spacebot.analysis.formatting import UNDEFINED, format_metric, format_value
from spacebot.analysis.metrics import TrialMetrics, ended_before_t_f, metric_ratio
from spacebot.sim.config import TrialConfig, with_overrides

ARM_MOVING_RADPS = 1e-3
"""RMS arm rate above which the arm 'keeps moving' after t_f (Sec. IV.D, Fig. 9a)."""
GOAL_HELD_M = 1e-3
"""Distance from the goal under which the end point 'maintained its position' (Sec. IV.D)."""
CLAIM_RATIO_MARGIN = 0.8
"""A "smaller" claim of Sec. IV.D needs (ii)/(i) ≤ 0.8: a figure 20 % below (i)'s, not a tie within noise."""
CLAIM_HALVED_RATIO = 0.5
"""A "halved" claim (Fig. 9b, 9f) needs (ii)/(i) ≤ 0.5."""
REST_TRIAL_OVERRIDES: dict[str, Any] = {"controller.kind": "simultaneous", "trajectory.distance_m": 0.0}
"""What turns trial (ii) into its *rest trial*: the same law (eq. 18), plant, sensors and seed, with the end
point commanded to stay where it starts. Its arm moves on sensor noise alone, the floor against which
"the arm keeps moving after t_f" is judged."""


def rest_trial_config(config: TrialConfig) -> TrialConfig:
    """The rest trial of ``config`` (see :data:`REST_TRIAL_OVERRIDES`): same plant, sensors and seed."""
    return with_overrides(config, REST_TRIAL_OVERRIDES)


class Judged(Protocol):
    """Anything judged against a bar and printed as a claim is: a name, a verdict and the figures it reads."""

    @property
    def name(self) -> str: ...
    @property
    def holds(self) -> bool | None: ...
    @property
    def figure(self) -> str: ...


@dataclass(frozen=True)
class ClaimResult:
    """One claim of Sec. IV.D, judged.

    Attributes:
        name: the claim (``tip_vibration_halved`` …).
        holds: True (holds), False (fails), None (n/a: a metric it reads is undefined, e.g. a trial that
            ended before t_f, or the rest trial it needs was not run).
        figure: the figures it is judged on and the bar, e.g. ``(ii)/(i) = 0.022 ≤ 0.5``.
        margin: how many times over the figure clears its bar: bar / figure for a bar from above (≤, <), figure /
            bar for one from below (>), the smaller of the two for the arm's claim; ≥ 1 (> 1 for a strict bar)
            where the claim holds, below 1 where it fails, NaN where it cannot be judged.
    """

    name: str
    holds: bool | None
    figure: str
    margin: float = math.nan


def _over(larger: float, smaller: float) -> float:
    """larger / smaller, the margin of a bar: inf when ``smaller`` is 0 and ``larger`` is not."""
    if smaller == 0.0:
        return math.inf if larger > 0.0 else math.nan
    return larger / smaller


def _ratio_claim(name: str, metric: str, bar: float, rigid: TrialMetrics, simultaneous: TrialMetrics) -> ClaimResult:
    a, b = getattr(rigid, metric), getattr(simultaneous, metric)
    ratio = metric_ratio(b, a)
    figure = f"(ii)/(i) = {format_metric(ratio, '.3g')} ≤ {bar:g}"
    if math.isnan(ratio):
        return ClaimResult(name, None, figure)
    return ClaimResult(name, bool(ratio <= bar), figure, _over(bar, ratio))


def _arm_claim(simultaneous: TrialMetrics, rest: TrialMetrics | None) -> ClaimResult:
    name = "arm_keeps_moving_after_t_f"
    s = simultaneous.arm_rate_rms_after_radps
    metric = "arm_rate_rms_after_radps"
    if rest is None:
        return ClaimResult(name, None, f"(ii) {format_value(metric, s)}; no rest trial to judge it against")
    r = rest.arm_rate_rms_after_radps
    ratio = metric_ratio(r, s)
    figure = (
        f"(ii) {format_value(metric, s)} > {format_value(metric, ARM_MOVING_RADPS)}, "
        f"rest/(ii) = {format_metric(ratio, '.3g')} ≤ {CLAIM_RATIO_MARGIN:g}"
    )
    if math.isnan(s) or math.isnan(r):
        return ClaimResult(name, None, figure)
    margin = min(_over(s, ARM_MOVING_RADPS), _over(CLAIM_RATIO_MARGIN, ratio))
    return ClaimResult(name, bool(s > ARM_MOVING_RADPS and r <= CLAIM_RATIO_MARGIN * s), figure, margin)


def _goal_claim(rigid: TrialMetrics, simultaneous: TrialMetrics) -> ClaimResult:
    s, r = simultaneous.goal_max_distance_after_m, rigid.goal_max_distance_after_m
    metric = "goal_max_distance_after_m"
    figure = f"(ii) {format_value(metric, s)} < {format_value(metric, GOAL_HELD_M)}; (i) {format_value(metric, r)}"
    name = "end_point_holds_goal_after_t_f"
    if math.isnan(s):
        return ClaimResult(name, None, figure)
    return ClaimResult(name, bool(s < GOAL_HELD_M), figure, _over(GOAL_HELD_M, s))


def claim_results(
    rigid: TrialMetrics, simultaneous: TrialMetrics, rest: TrialMetrics | None = None
) -> tuple[ClaimResult, ...]:
    """The claims of Sec. IV.D (Fig. 9), each with its figures and its bar:

    - (c) the end-point velocity error of (ii) is smaller than (i)'s, during and after t_f;
    - (e) the position error during the motion and the oscillation after it are smaller in (ii);
    - (a) in (ii) the arm keeps moving after t_f — faster than :data:`ARM_MOVING_RADPS` and than in
      the rest trial ``rest`` by the margin (rest ≤ 0.8 × (ii)): with noisy sensors the arm of any
      trial moves a little, so only motion beyond the rest trial's is the null-space suppression — while
      the end point holds the goal (within 1 mm; (i)'s figure is shown beside);
    - (b) the residual tip vibration of (ii) is at most half of (i)'s;
    - (f) the base attitude vibration of (ii) is at most half of (i)'s.

    "Smaller" is (ii)/(i) ≤ :data:`CLAIM_RATIO_MARGIN`, "halved" (ii)/(i) ≤ :data:`CLAIM_HALVED_RATIO`.
    A claim is n/a (``holds`` None) when a metric it reads is undefined (NaN), when any trial it reads
    ended before t_f (:func:`ended_before_t_f`: every claim is about the whole motion), and the arm's
    claim without a rest trial.
    """
    results = [
        _ratio_claim(name, metric, CLAIM_RATIO_MARGIN, rigid, simultaneous)
        for name, metric in (
            ("velocity_error_during_smaller", "velocity_rms_error_during_mps"),
            ("velocity_error_after_smaller", "velocity_rms_error_after_mps"),
            ("position_error_during_smaller", "position_max_error_during_m"),
            ("position_oscillation_after_smaller", "position_oscillation_after_m"),
        )
    ]
    results += [_arm_claim(simultaneous, rest), _goal_claim(rigid, simultaneous)]
    results += [
        _ratio_claim("tip_vibration_halved", "residual_tip_rms_m", CLAIM_HALVED_RATIO, rigid, simultaneous),
        _ratio_claim(
            "base_attitude_oscillation_halved", "base_attitude_oscillation_rad", CLAIM_HALVED_RATIO, rigid, simultaneous
        ),
    ]
    short = [m for m in (rigid, simultaneous, rest) if m is not None and ended_before_t_f(m)]
    if short:
        ends = ", ".join(f"{m.duration_s:g} s" for m in short)
        results = [
            replace(c, holds=None, figure=f"n/a: a trial ends before t_f ({ends})", margin=math.nan) for c in results
        ]
    return tuple(results)


def paper_claims(
    rigid: TrialMetrics, simultaneous: TrialMetrics, rest: TrialMetrics | None = None
) -> dict[str, bool | None]:
    """The claims of :func:`claim_results` as ``{claim: True (holds) | False (fails) | None (n/a)}``.

    ``rest`` is the rest trial's metrics (:func:`rest_trial_config`); without it the arm's claim is n/a.
    """
    return {c.name: c.holds for c in claim_results(rigid, simultaneous, rest)}


def claim_mark(holds: bool | None) -> str:
    """A claim as a check box, all five characters wide: "[x]" holds, "[ ]" fails, "[n/a]" cannot be evaluated."""
    return f"[{UNDEFINED}]" if holds is None else f"[{'x' if holds else ' '}]  "


_FIGURE_END = 2 + 5 + 1 + 36 + 1 + 56
"""Where the margins start in :func:`format_claim`'s lines: past the widest figure of :func:`claim_results`."""


def format_margin(margin: float) -> str:
    """A claim's margin as printed: ``"margin ×1.41"`` (the figure clears its bar 1.41 times over), ``""`` when
    there is none (NaN)."""
    return "" if math.isnan(margin) else f"margin ×{margin:.3g}"


def format_claim(claim: Judged) -> str:
    """One printed line: the check box, the name, the figures with the bar, and the margin when the claim has one
    (``[x]   tip_vibration_halved   (ii)/(i) = 0.0356 ≤ 0.5   margin ×14``)."""
    margin = format_margin(getattr(claim, "margin", math.nan))
    line = f"  {claim_mark(claim.holds)} {claim.name:36s} {claim.figure}"
    return f"{line:{_FIGURE_END}s}   {margin}" if margin else line
