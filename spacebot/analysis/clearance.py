"""How close a logged trial's bodies came to each other: the clearance of the pairs that must not touch.

The pairs, their distances and the rule for pairs in contact at rest are :mod:`spacebot.model.collision`'s.
The log is sampled every ``every``-th control step (:data:`DEFAULT_EVERY`: every 20 ms at the 500 Hz loop).
Between two samples a pair's distance changes by at most the relative speed of its two bodies times the
sample period. In the paper's trial (ii) the smallest clearance changes by under 1 mm between two samples
(:attr:`ClearanceHistory.max_step_m` measures it on any log), and the sampled minimum is within 2 µm of the
one over every control step (17.501 against 17.500 mm; on the first layout, whose 2 cm shoulder standoff let
link 1 into the base, −11.043 against −11.044 mm): an overlap of a millimetre cannot pass unseen. Checking
500 samples of the paper's robot (13 box pairs) costs 12-25 ms; of a servicer (70-190 pairs of convex hulls
and boxes), 50-130 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spacebot.errors import ParameterError
from spacebot.model.collision import CollisionModel, collision_model
from spacebot.model.robot import SpaceRobot
from spacebot.sim.trial import Trial

DEFAULT_EVERY = 10
"""Sample every 10th control step (50 Hz at the 2 ms control period)."""


@dataclass(frozen=True)
class Clearance:
    """The smallest clearance over a trial, where and when it happens.

    Attributes:
        min_clearance_m: the smallest clearance over the samples and the pairs [m] (distance, or distance
            lost since rest for a pair in contact at rest; negative: overlap).
        pair: the two URDF links of that pair (the base or arm side first).
        geometries: the two geometry objects of that pair.
        t_s: when it happens [s].
        penetrating: whether any pair collides at any sample (clearance ≤ 0; for a pair in contact at rest,
            clearance below −:data:`~spacebot.model.collision.CONTACT_TOLERANCE_M`).
        sample_period_s: time between two samples [s].
        n_samples: how many samples were checked.
    """

    min_clearance_m: float
    pair: tuple[str, str]
    geometries: tuple[str, str]
    t_s: float
    penetrating: bool
    sample_period_s: float
    n_samples: int


@dataclass(frozen=True)
class ClearanceHistory:
    """The smallest clearance at each sample of a trial.

    Attributes:
        t_s: sample times [s], S.
        clearance_m: the smallest clearance over the pairs at each sample [m], S.
        pair_index: which pair of ``collision`` it is, S.
        colliding: whether any pair collides at that sample, S.
        sample_period_s: time between two samples [s] (the last sample, the trial's end, may be closer).
        collision: the collision model (pairs, names, distances at rest).
    """

    t_s: np.ndarray
    clearance_m: np.ndarray
    pair_index: np.ndarray
    colliding: np.ndarray
    sample_period_s: float
    collision: CollisionModel

    @property
    def max_step_m(self) -> float:
        """The largest change of the smallest clearance between two samples [m] (how coarse the sampling is)."""
        return float(np.max(np.abs(np.diff(self.clearance_m)))) if len(self.clearance_m) > 1 else 0.0

    def summary(self) -> Clearance:
        """The smallest clearance over the history (the first sample where it happens)."""
        k = int(np.argmin(self.clearance_m))
        pair = int(self.pair_index[k])
        return Clearance(
            min_clearance_m=float(self.clearance_m[k]),
            pair=self.collision.links[pair],
            geometries=self.collision.geometry_names[pair],
            t_s=float(self.t_s[k]),
            penetrating=bool(np.any(self.colliding)),
            sample_period_s=self.sample_period_s,
            n_samples=len(self.t_s),
        )


def clearance_along(collision: CollisionModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The smallest clearance, its pair and whether any pair collides, at each configuration of ``q`` (S × nq)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    nq = collision.robot.model.nq
    if q.shape[1] != nq:
        raise ParameterError(f"configurations have {q.shape[1]} entries, the robot's model has nq = {nq}")
    data = collision.new_data()
    out_clearance, out_pair = np.empty(len(q)), np.empty(len(q), dtype=np.int64)
    out_colliding = np.zeros(len(q), dtype=bool)
    for s, qs in enumerate(q):
        clearances = collision.clearances(collision.distances(qs, data))
        k = int(np.argmin(clearances))
        out_clearance[s], out_pair[s] = clearances[k], k
        out_colliding[s] = bool(np.any(collision.colliding(clearances)))
    return out_clearance, out_pair, out_colliding


def clearance_history(
    trial: Trial, robot: SpaceRobot, *, every: int = DEFAULT_EVERY, collision: CollisionModel | None = None
) -> ClearanceHistory:
    """The smallest clearance at every ``every``-th control step of ``trial`` (and its last).

    ``robot`` is the plant the trial ran on (its q must fit the log); ``collision`` a prebuilt model of it.
    """
    if not isinstance(every, int) or isinstance(every, bool) or every < 1:
        raise ParameterError(f"every must be a positive int (control steps between samples), got {every!r}")
    if len(trial.t) == 0:
        raise ParameterError("the trial has no samples")
    collision = collision_model(robot) if collision is None else collision
    if collision.robot is not robot:
        raise ParameterError("the collision model was built for another robot than the one given")
    index = np.arange(0, len(trial.t), every)
    if index[-1] != len(trial.t) - 1:
        index = np.append(index, len(trial.t) - 1)
    clearance, pair, colliding = clearance_along(collision, trial.q[index])
    return ClearanceHistory(
        t_s=trial.t[index].copy(),
        clearance_m=clearance,
        pair_index=pair,
        colliding=colliding,
        sample_period_s=every * trial.control_period_s,
        collision=collision,
    )


def trial_clearance(
    trial: Trial, robot: SpaceRobot, *, every: int = DEFAULT_EVERY, collision: CollisionModel | None = None
) -> Clearance:
    """The smallest clearance of ``trial`` (run on ``robot``) over its samples, with the pair and the time."""
    return clearance_history(trial, robot, every=every, collision=collision).summary()


__all__ = ["DEFAULT_EVERY", "Clearance", "ClearanceHistory", "clearance_along", "clearance_history", "trial_clearance"]
