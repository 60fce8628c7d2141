"""The verdict of one paper experiment: (i), (ii) and the rest trial measured, the claims of Sec. IV.D judged
(the bodies' clearance among them) and the targets; what ``spacebot compare`` prints and a seed study counts."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from spacebot.analysis.clearance import Clearance, trial_clearance
from spacebot.analysis.metrics import (
    DEFAULT_TARGETS,
    ClaimResult,
    Target,
    TargetResult,
    TrialMetrics,
    claim_results,
    evaluate_targets,
    trial_metrics,
)
from spacebot.model.robot import SpaceRobot
from spacebot.sim.trial import Trial

KINDS = ("rigid", "simultaneous")
"""The two experiments of the paper, (i) and (ii), by ``controller.kind``."""


@dataclass(frozen=True)
class Verdict:
    """One experiment's figures and judgements.

    Attributes:
        metrics: of ``rigid``, ``simultaneous`` and ``rest``.
        clearances: of ``rigid`` and ``simultaneous``, with their plants' geometry.
        claims: the claims of Sec. IV.D, ``no_body_penetrates_another`` last.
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
    """The verdict of (i) and (ii) (``trials`` by kind, run on ``plants``, the plants' robots) and the rest trial."""
    metrics = {kind: trial_metrics(trials[kind]) for kind in KINDS}
    metrics["rest"] = trial_metrics(rest)
    claims = list(claim_results(metrics["rigid"], metrics["simultaneous"], metrics["rest"]))
    # the bodies that must not touch, with the plant's geometry: a penetrating trial fails this claim
    clearances = {kind: trial_clearance(trials[kind], plants[kind]) for kind in KINDS}
    penetrating = any(c.penetrating for c in clearances.values())
    min_clearance_m = min(c.min_clearance_m for c in clearances.values())
    claims.append(
        ClaimResult(
            "no_body_penetrates_another",
            not penetrating,
            f"min clearance {min_clearance_m * 1e3:.2f} mm ((i) {clearances['rigid'].min_clearance_m * 1e3:.2f}, "
            f"(ii) {clearances['simultaneous'].min_clearance_m * 1e3:.2f})",
        )
    )
    judged = evaluate_targets(
        targets, metrics["rigid"], metrics["simultaneous"], penetrating=penetrating, min_clearance_m=min_clearance_m
    )
    return Verdict(metrics, clearances, tuple(claims), judged)


__all__ = ["KINDS", "Verdict", "experiment_verdict"]
