"""The axes of a sweep: grid axes, Monte Carlo axes and their distributions, and the picture's axes.

An axis varies one dotted config field (:func:`config_value` reads it). A random axis draws from its own
stream, seeded by the sampler's seed and the axis's name, so adding an axis leaves the others' draws unchanged.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from spacebot.sim.config import TrialConfig

DISTRIBUTIONS: tuple[str, ...] = ("choice", "normal", "random", "uniform")
SEED_LIMIT = 2**31
"""``{random = N}`` draws N distinct integers in [0, SEED_LIMIT)."""


@dataclass(frozen=True)
class GridAxis:
    """A grid axis: the config field ``key`` (dotted) takes each of ``values`` in turn."""

    key: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class RandomAxis:
    """A Monte Carlo axis over the config field ``key``.

    ``kind`` and ``args``: ``"random"`` (N,) N distinct random integers (seeds), crossed with the rest;
    ``"uniform"`` (lo, hi), ``"normal"`` (mu, sigma) (clipped to ``clip`` if given) and ``"choice"``
    (the values) are drawn once per sample.
    """

    key: str
    kind: str
    args: tuple[Any, ...]
    clip: tuple[float, float] | None = None

    @property
    def per_sample(self) -> bool:
        """True for the axes drawn once per sample (all but ``random``, whose values are crossed)."""
        return self.kind != "random"

    @property
    def range_hint(self) -> str:
        """What to change when a draw leaves the field's range (appended to the error), or ``""``."""
        if self.kind == "normal":
            return "; the normal draws leave the field's range: add clip = [lo, hi] or reduce sigma"
        if self.kind == "random":
            return f"; {{random = N}} draws integers in [0, {SEED_LIMIT}): use a grid or choice for this field"
        return ""

    def draw(self, sampler_seed: int, samples: int) -> tuple[Any, ...]:
        """The axis's values: N seeds for ``random``, else ``samples`` draws, from its own stream."""
        stream = np.random.SeedSequence(sampler_seed, spawn_key=(zlib.crc32(self.key.encode()),))
        rng = np.random.default_rng(stream)
        if self.kind == "random":
            return tuple(int(v) for v in rng.choice(SEED_LIMIT, size=int(self.args[0]), replace=False))
        if self.kind == "uniform":
            values = rng.uniform(self.args[0], self.args[1], samples)
        elif self.kind == "normal":
            values = rng.normal(self.args[0], self.args[1], samples)
        else:
            return tuple(self.args[i] for i in rng.integers(0, len(self.args), samples))
        if self.clip is not None:
            values = np.clip(values, *self.clip)
        return tuple(float(v) for v in values)


@dataclass(frozen=True)
class PlotSpec:
    """The picture of a sweep: ``metric`` over axis ``x`` (line) or over ``x`` and ``y`` (heat map)."""

    x: str
    metric: str
    y: str | None = None


def config_value(config: TrialConfig, key: str) -> Any:
    """The value of the dotted ``key`` (e.g. ``controller.D_c``) in ``config``."""
    value: Any = config
    for part in key.split("."):
        value = getattr(value, part)
    return value
