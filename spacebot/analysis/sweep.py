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
results land in ``DIR/results/part-*.parquet`` as they finish, keyed by :func:`trial_hash`, and are
consolidated into ``DIR/results.parquet`` at the end. A rerun into the same DIR skips finished trials.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import os
import sys
import time
import types
import uuid
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spacebot.analysis._sweep_worker import STATUS_FAILED, STATUS_OK, run_trial_task
from spacebot.analysis.metrics import TrialMetrics
from spacebot.errors import ParameterError, SpacebotError
from spacebot.sim.config import TrialConfig, from_dict, read_config_data, to_dict, with_overrides

if TYPE_CHECKING:
    import pandas as pd
    from distributed import Client
    from matplotlib.figure import Figure


METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TrialMetrics))
"""The metrics a spec may keep (the fields of :class:`spacebot.analysis.metrics.TrialMetrics`)."""
SPEC_KEYS: tuple[str, ...] = ("base", "base_config", "grid", "keep_logs", "metrics", "name", "plot", "random")
RANDOM_OPTIONS: tuple[str, ...] = ("samples", "seed")
"""Keys of the ``[random]`` table that configure the sampler rather than name an axis."""
DISTRIBUTIONS: tuple[str, ...] = ("choice", "normal", "random", "uniform")
PLOT_KEYS: tuple[str, ...] = ("metric", "x", "y")
SEED_LIMIT = 2**31
"""``{random = N}`` draws N distinct integers in [0, SEED_LIMIT)."""
MAX_TRIALS = 1_000_000
"""A spec expanding to more trials than this is refused (split the campaign)."""
RESULTS_PARTS = "results"
"""Sub-folder of DIR with one small Parquet file per batch of finished trials."""
RESULTS_FILE = "results.parquet"
RESULTS_CSV = "results.csv"
SPEC_FILE = "spec.json"
POLL_S = 0.05
"""How often the sweep looks for finished trials when none is ready [s]."""
LOGS = "logs"
META_COLUMNS: tuple[str, ...] = ("status", "error", "wall_s", "worker", "finished_at", "log")
"""Columns after the parameters and metrics of a results row."""


# ----------------------------------------------------------------------------------------------------
# The spec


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


@dataclass(frozen=True)
class SweepPoint:
    """One trial of a sweep: its position, the axis values (canonical, as the config holds them), the
    full config as plain data (what the task receives) and its :func:`trial_hash`."""

    trial: int
    params: dict[str, Any]
    config_data: dict[str, Any]
    hash: str

    @property
    def config(self) -> TrialConfig:
        """The trial's :class:`TrialConfig`."""
        return from_dict(TrialConfig, self.config_data)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base config, axes, sampler, metrics to keep; see the module docstring."""

    base: TrialConfig = field(default_factory=TrialConfig)
    grid: tuple[GridAxis, ...] = ()
    random: tuple[RandomAxis, ...] = ()
    samples: int = 1
    """Joint draws of the per-sample random axes (1 when there are none)."""
    seed: int = 0
    """Seed of the sampler of the random axes (not of the trials' sensor noise: that is ``sensors.seed``)."""
    metrics: tuple[str, ...] = METRIC_NAMES
    keep_logs: bool = False
    plot: PlotSpec | None = None
    name: str = "sweep"

    @property
    def axes(self) -> tuple[str, ...]:
        """The dotted config keys the sweep varies, in column order: grid, seeds, per-sample axes."""
        seeds = [a.key for a in self.random if not a.per_sample]
        return (*(a.key for a in self.grid), *seeds, *(a.key for a in self.random if a.per_sample))

    @property
    def n_trials(self) -> int:
        """Number of trials: grid points × crossed seeds × samples (before identical draws collapse)."""
        n = math.prod(len(a.values) for a in self.grid)
        n *= math.prod(int(a.args[0]) for a in self.random if not a.per_sample)
        return n * self.samples

    def points(self) -> list[SweepPoint]:
        """Every trial of the sweep, in a fixed order; every axis value validated on the base config.

        A trial is a deterministic function of its config, so identical configs (choice axes may draw the
        same values twice) are one trial. The configs are assembled as plain data: each distinct axis
        value went through :func:`spacebot.sim.config.with_overrides` once (numeric draws: their extremes,
        the range checks being monotone), so expanding 10^4 trials takes a fraction of a second.
        """
        seeds = [a for a in self.random if not a.per_sample]
        sampled = [a for a in self.random if a.per_sample]
        columns: dict[str, list[tuple[Any, Any]]] = {}  # key -> [(value as the config holds it, plain)]
        for g in self.grid:
            columns[g.key] = [self._canonical(g.key, v, f"grid.{g.key}") for v in g.values]
        for r in self.random:
            values = r.draw(self.seed, self.samples)
            where, hint = f"random.{r.key}", _draw_hint(r)
            if r.kind == "choice":  # values may be lists (unhashable): look them up by position
                table = [self._canonical(r.key, v, where, hint) for v in r.args]
                columns[r.key] = [table[r.args.index(v)] for v in values]
            else:  # numbers of the field's own type: validate the extremes
                for v in (min(values), max(values)):
                    self._canonical(r.key, v, where, hint)
                columns[r.key] = [(v, v) for v in values]
        base = to_dict(self.base)
        crossed = [a.key for a in self.grid] + [a.key for a in seeds]
        points: list[SweepPoint] = []
        seen: set[str] = set()
        for combo in itertools.product(*(range(len(columns[k])) for k in crossed)):
            for j in range(self.samples):
                chosen = [(k, columns[k][i]) for k, i in zip(crossed, combo, strict=True)]
                chosen += [(a.key, columns[a.key][j]) for a in sampled]
                data = _with_plain(base, {k: plain for k, (_, plain) in chosen})
                digest = _data_hash(data)
                if digest in seen:
                    continue
                seen.add(digest)
                params = {k: _canonical(value) for k, (value, _) in chosen}
                points.append(SweepPoint(len(points), {k: params[k] for k in self.axes}, data, digest))
        return points

    def _canonical(self, key: str, value: Any, where: str, hint: str = "") -> tuple[Any, Any]:
        """(the value as a validated config holds it, as plain data), or a ParameterError naming ``where``."""
        try:
            config = with_overrides(self.base, {key: value})
        except ParameterError as exc:
            raise ParameterError(f"sweep spec {where}: {exc}{hint}") from None
        node: Any = to_dict(config)
        for part in key.split("."):
            node = node[part]
        return config_value(config, key), node

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain data (written to DIR/spec.json beside the results)."""
        return {
            "name": self.name,
            "base": to_dict(self.base),
            "grid": {a.key: list(a.values) for a in self.grid},
            "random": {a.key: {a.kind: list(a.args), **({"clip": list(a.clip)} if a.clip else {})} for a in self.random}
            | {"samples": self.samples, "seed": self.seed},
            "metrics": list(self.metrics),
            "keep_logs": self.keep_logs,
            "plot": dataclasses.asdict(self.plot) if self.plot else None,
            "axes": list(self.axes),
            "n_trials": self.n_trials,
        }


def _draw_hint(axis: RandomAxis) -> str:
    if axis.kind == "normal":
        return "; the normal draws leave the field's range: add clip = [lo, hi] or reduce sigma"
    if axis.kind == "random":
        return f"; {{random = N}} draws integers in [0, {SEED_LIMIT}): use a grid or choice for this field"
    return ""


def config_value(config: TrialConfig, key: str) -> Any:
    """The value of the dotted ``key`` (e.g. ``controller.D_c``) in ``config``."""
    value: Any = config
    for part in key.split("."):
        value = getattr(value, part)
    return value


def _canonical(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def trial_hash(config: TrialConfig) -> str:
    """sha256 (hex) of the canonical JSON of the full trial config: the key of a trial's results row."""
    return _data_hash(to_dict(config))


def _data_hash(data: dict[str, Any]) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _with_plain(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of the plain config ``data`` with dotted keys set (only the sections on the way are copied)."""
    out = dict(data)
    for dotted, value in values.items():
        node = out
        *parents, leaf = dotted.split(".")
        for part in parents:
            node[part] = dict(node[part])
            node = node[part]
        node[leaf] = value
    return out


def _unknown(kind: str, name: str, valid: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, valid, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return f"unknown {kind} {name!r}{hint}; valid: {', '.join(valid)}"


def _check_axis_value(base: TrialConfig, where: str, key: str, value: Any, hint: str = "") -> None:
    try:
        with_overrides(base, {key: value})
    except ParameterError as exc:
        raise ParameterError(f"sweep spec {where}: {exc}{hint}") from None


def _is_distribution(value: Any) -> bool:
    return isinstance(value, dict) and any(k in DISTRIBUTIONS for k in value)


def _flatten(table: Mapping[str, Any], where: str, is_leaf: Callable[[Any], bool]) -> dict[str, Any]:
    """TOML's dotted keys nest (``controller.D_c = ...`` is ``{"controller": {"D_c": ...}}``): undo that."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict) and not is_leaf(value):
            if not value:
                raise ParameterError(f"sweep spec {where}.{key} is an empty table; give it values")
            out.update({f"{key}.{k}": v for k, v in _flatten(value, f"{where}.{key}", is_leaf).items()})
        else:
            out[key] = value
    return out


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"sweep spec {where} must be a finite number, got {value!r}")
    return float(value)


def _positive_int(where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise ParameterError(f"sweep spec {where} must be an integer >= 1, got {value!r}")
    return value


def _parse_base(data: Mapping[str, Any], root: Path) -> TrialConfig:
    """The base trial: the robot's own defaults, then ``base_config``'s keys, then ``[base]``'s."""
    from spacebot.sim.setup import default_config

    layers: list[tuple[str, Mapping[str, Any]]] = []
    if "base_config" in data:
        path = data["base_config"]
        if not isinstance(path, str):
            raise ParameterError(f"sweep spec base_config must be a path (string), got {path!r}")
        try:
            raw = read_config_data(root / path)
            from_dict(TrialConfig, raw)  # validates the file, with messages naming its keys
            layers.append((f"base_config = {path!r}", raw))
        except ParameterError as exc:
            raise ParameterError(f"sweep spec base_config = {path!r}: {exc}") from None
    table = data.get("base", {})
    if not isinstance(table, dict):
        raise ParameterError(f"sweep spec [base] must be a table of trial config keys, got {table!r}")
    layers.append(("[base]", table))
    robot = next((str(layer["robot"]) for _, layer in reversed(layers) if "robot" in layer), "")
    try:
        merged = to_dict(default_config(robot))
    except ParameterError as exc:
        raise ParameterError(f"sweep spec robot = {robot!r}: {exc}") from None
    for where, layer in layers:
        _deep_update(merged, layer)
        try:
            from_dict(TrialConfig, merged)
        except ParameterError as exc:
            raise ParameterError(f"sweep spec {where}: {exc}") from None
    return from_dict(TrialConfig, merged)


def _deep_update(target: dict[str, Any], update: Mapping[str, Any]) -> None:
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(target.get(key), dict):
            _deep_update(target[key], value)
        else:
            target[key] = value


def _parse_grid(table: Any, base: TrialConfig) -> tuple[GridAxis, ...]:
    if not isinstance(table, dict):
        raise ParameterError(f"sweep spec [grid] must be a table of `key = [values]`, got {table!r}")
    axes = []
    for key, values in _flatten(table, "grid", lambda v: False).items():
        where = f"grid.{key}"
        if not isinstance(values, list) or not values:
            raise ParameterError(f"sweep spec {where} must be a non-empty list of values, got {values!r}")
        for v in values:
            _check_axis_value(base, where, key, v)
        seen = [config_value(with_overrides(base, {key: v}), key) for v in values]
        for i, v in enumerate(seen):
            if v in seen[:i]:
                raise ParameterError(f"sweep spec {where} lists {values[i]!r} twice; each value once")
        axes.append(GridAxis(key, tuple(values)))
    return tuple(axes)


def _parse_random_axis(key: str, entry: Any, base: TrialConfig) -> RandomAxis:
    where = f"random.{key}"
    forms = "{random = N}, {uniform = [lo, hi]}, {normal = [mu, sigma]} (optional clip = [lo, hi]) or {choice = [...]}"
    if not _is_distribution(entry):
        raise ParameterError(f"sweep spec {where} must be one of {forms}, got {entry!r}")
    kinds = [k for k in entry if k in DISTRIBUTIONS]
    extra = sorted(set(entry) - set(DISTRIBUTIONS) - {"clip"})
    if len(kinds) != 1 or extra:
        bad = extra[0] if extra else " and ".join(kinds)
        raise ParameterError(f"sweep spec {where}: {bad!r} is not allowed here; give exactly one of {forms}")
    kind, arg = kinds[0], entry[kinds[0]]
    if "clip" in entry and kind != "normal":
        raise ParameterError(f"sweep spec {where}: clip applies to a normal axis only")
    clip: tuple[float, float] | None = None
    if kind == "random":
        n = _positive_int(f"{where}.random (the number of seeds)", arg)
        if n > SEED_LIMIT // 2:
            raise ParameterError(f"sweep spec {where}: random = {n} is more seeds than can be drawn distinct")
        axis = RandomAxis(key, kind, (n,))
        _check_axis_value(base, where, key, 0, hint=_draw_hint(axis))
        current = config_value(base, key)
        if isinstance(current, bool) or not isinstance(current, int):
            raise ParameterError(
                f"sweep spec {where}: {{random = N}} draws integer seeds but {key} is not an integer "
                "field; use {uniform = [lo, hi]}, {normal = [mu, sigma]} or {choice = [...]}"
            )
        _check_axis_value(base, where, key, SEED_LIMIT - 1, hint=_draw_hint(axis))
        return axis
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise ParameterError(f"sweep spec {where}.choice must be a non-empty list, got {arg!r}")
        for v in arg:
            _check_axis_value(base, where, key, v)
        return RandomAxis(key, kind, tuple(arg))
    if not isinstance(arg, list) or len(arg) != 2:
        names = "[lo, hi]" if kind == "uniform" else "[mu, sigma]"
        raise ParameterError(f"sweep spec {where}.{kind} must be {names}, got {arg!r}")
    a, b = _number(f"{where}.{kind}[0]", arg[0]), _number(f"{where}.{kind}[1]", arg[1])
    if kind == "uniform":
        if a >= b:
            raise ParameterError(f"sweep spec {where}: uniform = [{a:g}, {b:g}] needs lo < hi")
        for v in (a, b):
            _check_axis_value(base, f"{where} (uniform bound)", key, v)
    else:
        if b <= 0:
            raise ParameterError(f"sweep spec {where}: normal = [{a:g}, {b:g}] needs sigma > 0")
        _check_axis_value(base, f"{where} (normal mean)", key, a)
        if "clip" in entry:
            c = entry["clip"]
            if not isinstance(c, list) or len(c) != 2:
                raise ParameterError(f"sweep spec {where}.clip must be [lo, hi], got {c!r}")
            clip = (_number(f"{where}.clip[0]", c[0]), _number(f"{where}.clip[1]", c[1]))
            if clip[0] >= clip[1]:
                raise ParameterError(f"sweep spec {where}: clip = [{clip[0]:g}, {clip[1]:g}] needs lo < hi")
            for v in clip:
                _check_axis_value(base, f"{where} (clip bound)", key, v)
    return RandomAxis(key, kind, (a, b), clip)


def _parse_random(table: Any, base: TrialConfig) -> tuple[tuple[RandomAxis, ...], int, int]:
    if not isinstance(table, dict):
        raise ParameterError(f"sweep spec [random] must be a table, got {table!r}")
    options = {k: table[k] for k in RANDOM_OPTIONS if k in table}
    axes_table = {k: v for k, v in table.items() if k not in RANDOM_OPTIONS}
    axes = tuple(_parse_random_axis(k, v, base) for k, v in _flatten(axes_table, "random", _is_distribution).items())
    seed = options.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"sweep spec random.seed (the sampler's seed) must be an integer >= 0, got {seed!r}")
    per_sample = [a.key for a in axes if a.per_sample]
    if "samples" in options:
        samples = _positive_int("random.samples", options["samples"])
        if not per_sample:
            raise ParameterError(
                "sweep spec random.samples is set but no axis is drawn per sample; add a "
                "{uniform = ...}, {normal = ...} or {choice = ...} axis, or remove samples"
            )
    elif per_sample:
        raise ParameterError(f"sweep spec [random] needs samples = N for the axes {', '.join(per_sample)}")
    else:
        samples = 1
    return axes, samples, seed


def _parse_metrics(value: Any) -> tuple[str, ...]:
    if value is None:
        return METRIC_NAMES
    if not isinstance(value, list) or not value or not all(isinstance(m, str) for m in value):
        raise ParameterError(f"sweep spec metrics must be a non-empty list of metric names, got {value!r}")
    for m in value:
        if m not in METRIC_NAMES:
            raise ParameterError(f"sweep spec metrics: {_unknown('metric', m, METRIC_NAMES)}")
    if len(set(value)) != len(value):
        raise ParameterError("sweep spec metrics lists a metric twice")
    return tuple(value)


def _parse_plot(value: Any, axes: Sequence[str], grid: Sequence[GridAxis], metrics: Sequence[str]) -> PlotSpec | None:
    if value is None:
        if not grid:
            return None
        return PlotSpec(x=grid[0].key, y=grid[1].key if len(grid) > 1 else None, metric=metrics[0])
    if not isinstance(value, dict):
        raise ParameterError(f"sweep spec [plot] must be a table with x, y (optional) and metric, got {value!r}")
    unknown = sorted(set(value) - set(PLOT_KEYS))
    if unknown:
        raise ParameterError(f"sweep spec plot: {_unknown('key', unknown[0], PLOT_KEYS)}")
    for k in ("x", "y"):
        if k in value and value[k] not in axes:
            raise ParameterError(f"sweep spec plot.{k}: {_unknown('axis', str(value[k]), axes)}")
    if "x" not in value:
        raise ParameterError("sweep spec plot needs x = one of the axes: " + ", ".join(axes))
    metric = value.get("metric", metrics[0])
    if metric not in metrics:
        raise ParameterError(f"sweep spec plot.metric: {_unknown('metric', str(metric), metrics)}")
    return PlotSpec(x=value["x"], y=value.get("y"), metric=metric)


def parse_spec(data: Mapping[str, Any], *, root: str | Path = ".") -> SweepSpec:
    """Validate a sweep spec given as plain data (a parsed TOML document); ``root`` anchors ``base_config``.

    Raises:
        ParameterError: an unknown entry or config field, a bad range, an empty axis, an unknown
            metric; the message names the spec entry and the field.
    """
    if not isinstance(data, Mapping):
        raise ParameterError(f"a sweep spec must be a table, got {data!r}")
    unknown = sorted(set(data) - set(SPEC_KEYS))
    if unknown:
        raise ParameterError(f"sweep spec: {_unknown('entry', unknown[0], SPEC_KEYS)}")
    base = _parse_base(data, Path(root))
    grid = _parse_grid(data.get("grid", {}), base)
    random, samples, seed = _parse_random(data.get("random", {}), base)
    both = sorted({a.key for a in grid} & {a.key for a in random})
    if both:
        raise ParameterError(f"sweep spec: {both[0]} is both a grid and a random axis; keep one")
    metrics = _parse_metrics(data.get("metrics"))
    keep_logs = data.get("keep_logs", False)
    if not isinstance(keep_logs, bool):
        raise ParameterError(f"sweep spec keep_logs must be true or false, got {keep_logs!r}")
    name = data.get("name", "sweep")
    if not isinstance(name, str):
        raise ParameterError(f"sweep spec name must be a string, got {name!r}")
    axes = [a.key for a in grid] + [a.key for a in random]
    plot = _parse_plot(data.get("plot"), axes, grid, metrics)
    spec = SweepSpec(base, grid, random, samples, seed, metrics, keep_logs, plot, name)
    if spec.n_trials > MAX_TRIALS:
        raise ParameterError(f"sweep spec expands to {spec.n_trials} trials (more than {MAX_TRIALS}); split it")
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec from a TOML file (``base_config`` is relative to it)."""
    path = Path(path)
    data = read_config_data(path, what="sweep spec")
    data.setdefault("name", path.stem)
    return parse_spec(data, root=path.parent)


def as_spec(spec: SweepSpec | str | Path | Mapping[str, Any]) -> SweepSpec:
    """A :class:`SweepSpec` from a spec, a TOML file path, or plain data."""
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, str | Path):
        return load_spec(spec)
    return parse_spec(spec)


# ----------------------------------------------------------------------------------------------------
# The results table


def _part_files(out: Path) -> list[Path]:
    return sorted((out / RESULTS_PARTS).glob("part-*.parquet"))


def read_results(out: str | Path) -> pd.DataFrame:
    """The results table in DIR: ``results.parquet`` and every part written since, one row per trial hash
    (the latest row of a hash wins, so a retried trial replaces its failed row)."""
    import pandas as pd

    out = Path(out)
    files = ([out / RESULTS_FILE] if (out / RESULTS_FILE).is_file() else []) + _part_files(out)
    frames = [f for f in (pd.read_parquet(p) for p in files) if len(f)]
    if not frames:
        return pd.DataFrame()
    table = frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True)
    table = table.drop_duplicates("hash", keep="last")
    return table.sort_values("trial", kind="stable").reset_index(drop=True)


def _write_atomic(path: Path, write: Callable[[Path], Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(tmp)
    tmp.replace(path)


class _PartWriter:
    """Appends finished rows as small Parquet parts, at most one per ``flush_s``; never a row twice."""

    def __init__(self, out: Path, written: set[str], flush_s: float) -> None:
        self.out, self.written, self.flush_s = out, written, flush_s
        self.rows: list[dict[str, Any]] = []
        self.last = time.monotonic()
        self.count = 0

    def add(self, row: dict[str, Any]) -> bool:
        """Queue ``row`` unless its hash was written before; False if it was."""
        if row["hash"] in self.written:
            return False
        self.written.add(row["hash"])
        self.rows.append(row)
        self.tick()
        return True

    def tick(self) -> None:
        """Write the queued rows if the last part is ``flush_s`` old."""
        if self.rows and time.monotonic() - self.last >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        self.last = time.monotonic()
        if not self.rows:
            return
        import pandas as pd

        frame = pd.DataFrame(self.rows)
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self.count:05d}.parquet"
        _write_atomic(self.out / RESULTS_PARTS / name, lambda p: frame.to_parquet(p, index=False))
        self.rows, self.count = [], self.count + 1


def _consolidate(out: Path, csv: bool) -> pd.DataFrame:
    """Merge the parts into DIR/results.parquet (and results.csv), then remove the merged parts."""
    parts = _part_files(out)
    table = read_results(out)
    if len(table):
        _write_atomic(out / RESULTS_FILE, lambda p: table.to_parquet(p, index=False))
        if csv:
            _write_atomic(out / RESULTS_CSV, lambda p: table.to_csv(p, index=False))
    for p in parts:
        p.unlink(missing_ok=True)
    return table


# ----------------------------------------------------------------------------------------------------
# Running


class _Progress:
    """A tqdm bar over the trials to run, with ok / failed / remaining and tqdm's ETA."""

    def __init__(self, total: int, skipped: int, enabled: bool) -> None:
        self.ok = self.failed = 0
        self.total = total
        self.bar: Any = None
        if enabled and total:
            from tqdm import tqdm

            desc = f"sweep ({skipped} done before)" if skipped else "sweep"
            self.bar = tqdm(total=total, desc=desc, unit="trial", dynamic_ncols=True, smoothing=0.1)
            self._postfix()

    def _postfix(self) -> None:
        remaining = self.total - self.ok - self.failed
        self.bar.set_postfix_str(f"ok={self.ok} failed={self.failed} remaining={remaining}", refresh=False)

    def update(self, status: str) -> None:
        if status == STATUS_OK:
            self.ok += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._postfix()
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _row(point: SweepPoint, result: dict[str, Any], metrics: Sequence[str], out: Path) -> dict[str, Any]:
    log = None
    if result.get("log_npz") is not None:
        log = f"{LOGS}/{point.hash}.npz"
        _write_atomic(out / log, lambda p: p.write_bytes(result["log_npz"]))
    return {
        "trial": point.trial,
        "hash": point.hash,
        **point.params,
        **{m: float(result.get(m, math.nan)) for m in metrics},
        "status": result["status"],
        "error": result.get("error"),
        "wall_s": float(result.get("wall_s", math.nan)),
        "worker": result.get("worker"),
        "finished_at": datetime.now(timezone.utc),
        "log": log,
    }


def default_out(spec: SweepSpec) -> Path:
    """Where a sweep writes when no DIR is given: ``runs/sweep/<spec name>``."""
    return Path("runs") / "sweep" / spec.name


def run_sweep(
    spec: SweepSpec | str | Path | Mapping[str, Any],
    out: str | Path | None = None,
    *,
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    csv: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    flush_s: float = 1.0,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> pd.DataFrame:
    """Run a sweep on Dask and return its results table, one row per trial of the spec.

    Args:
        spec: a :class:`SweepSpec`, a TOML spec file, or the spec as plain data.
        out: the results folder DIR (default :func:`default_out`). Trials whose hash already has a row
            in DIR are skipped, so rerunning an interrupted sweep finishes it.
        client: an existing ``distributed.Client`` to use (left open).
        scheduler: address of an existing Dask scheduler (``tcp://host:8786``), used unchanged.
        workers: worker processes of the local cluster made when neither ``client`` nor ``scheduler``
            is given (default: one per core; one thread each).
        csv: also write DIR/results.csv.
        retry_failed: run again the trials whose row says ``failed``.
        progress: a tqdm bar with ok / failed / remaining and the ETA.
        flush_s: finished rows are written to DIR at least this often [s].
        on_result: called with each finished row (e.g. a live plot in a notebook).

    Columns: ``trial`` (position in the spec), ``hash`` (:func:`trial_hash`), the axes (dotted names),
    the metrics, ``status`` (ok / failed), ``error``, ``wall_s`` (the task's time), ``worker``,
    ``finished_at``, ``log`` (path in DIR of the trial's .npz, with ``keep_logs``). ``attrs`` holds
    ``ran``, ``skipped``, ``failed``, ``lost`` (tasks the cluster lost: rerun to finish) and ``out``.

    Raises:
        ParameterError: the spec is invalid (before anything runs).
        KeyboardInterrupt: Ctrl-C; every row finished until then is on disk.
    """
    spec = as_spec(spec)
    if scheduler and workers:
        raise ParameterError("--workers sizes the local cluster; an existing cluster (--scheduler) is used as it is")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
    points = spec.points()
    out = Path(out) if out is not None else default_out(spec)
    out.mkdir(parents=True, exist_ok=True)
    (out / SPEC_FILE).write_text(json.dumps(spec.to_dict(), indent=2, default=str) + "\n")
    existing = read_results(out)
    done: set[str] = set()
    if len(existing):
        keep = existing if not retry_failed else existing[existing["status"] == STATUS_OK]
        done = set(keep["hash"])
    todo = [p for p in points if p.hash not in done]
    stats = {"ran": 0, "skipped": len(points) - len(todo), "failed": 0, "lost": 0}
    if todo:
        from spacebot.analysis._sweep_cluster import dask_client as connect

        with connect(client, scheduler, workers) as dask_client:
            _run(dask_client, spec, todo, out, stats, progress, flush_s, on_result)
    table = _consolidate(out, csv)
    index = {p.hash: p.trial for p in points}
    if len(table):
        table = table[table["hash"].isin(index)].copy()
        table["trial"] = table["hash"].map(index)
        table = table.sort_values("trial").reset_index(drop=True)
    table.attrs.update(stats, out=str(out))
    return table


def _run(
    client: Client,
    spec: SweepSpec,
    todo: list[SweepPoint],
    out: Path,
    stats: dict[str, int],
    progress: bool,
    flush_s: float,
    on_result: Callable[[dict[str, Any]], None] | None,
) -> None:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    run = uuid.uuid4().hex[:8]  # a fresh key per run: never a cancelled task of an earlier run
    writer = _PartWriter(out, set(), flush_s)
    bar = _Progress(len(todo), stats["skipped"], progress)
    futures: list[Any] = []
    try:
        futures = client.map(
            run_trial_task,
            [p.config_data for p in todo],
            metrics=spec.metrics,
            keep_log=spec.keep_logs,
            key=[f"spacebot-trial-{p.hash[:16]}-{run}" for p in todo],
        )
        by_key = {f.key: p for f, p in zip(futures, todo, strict=True)}
        finished = as_completed(futures)
        while not finished.is_empty():
            batch = finished.next_batch(block=False)
            if not batch:
                writer.tick()  # rows of slow trials reach the disk within flush_s, not at the next row
                time.sleep(POLL_S)
                continue
            for future in batch:
                point = by_key[future.key]
                try:
                    result = future.result()
                except KilledWorker as exc:  # the trial took down its worker every time it ran
                    result = {"status": STATUS_FAILED, "error": f"KilledWorker: {exc}"}
                except Exception as exc:  # the cluster lost the task: no row, a rerun finishes it
                    stats["lost"] += 1
                    print(f"sweep: trial {point.trial} lost ({type(exc).__name__}: {exc})", file=sys.stderr)
                    continue
                finally:
                    future.release()
                row = _row(point, result, spec.metrics, out)
                if writer.add(row):
                    stats["ran"] += 1
                    stats["failed"] += row["status"] != STATUS_OK
                    bar.update(row["status"])
                    if on_result is not None:
                        on_result(row)
            writer.tick()
    except KeyboardInterrupt:
        writer.flush()
        bar.close()
        client.cancel(futures)
        print(
            f"sweep interrupted: {stats['ran']} trial(s) of this run and {stats['skipped']} from before are in "
            f"{out}; rerun the same command to finish the rest",
            file=sys.stderr,
        )
        raise
    finally:
        writer.flush()
        bar.close()


# ----------------------------------------------------------------------------------------------------
# Pictures


def _labels(values: Sequence[Any]) -> list[str]:
    return [f"{v:g}" if isinstance(v, int | float) and not isinstance(v, bool) else str(v) for v in values]


def _sorted_unique(series: pd.Series) -> list[Any]:
    values = list(dict.fromkeys(series.tolist()))
    try:
        return sorted(values)
    except TypeError:
        return values


LOG_SPAN = 20.0
"""A picture's colour (or y) scale is logarithmic by default when its values span more than this ratio."""


def _use_log(log: bool | None, values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    if log is not None:
        if log and values.size and values.min() <= 0:
            raise SpacebotError("a logarithmic scale needs positive values; leave out --log")
        return log
    return bool(values.size) and values.min() > 0 and values.max() / values.min() > LOG_SPAN


def sweep_plot(
    results: pd.DataFrame | str | Path,
    *,
    x: str,
    metric: str,
    y: str | None = None,
    agg: str = "mean",
    log: bool | None = None,
) -> Figure:
    """A heat map of ``metric`` over axes ``x`` and ``y``, or a line plot over ``x`` alone.

    Each cell (or point) aggregates (``agg``: mean, median, min or max) the ``ok`` trials that share
    its axis values, i.e. over the other axes (seeds, Monte Carlo samples); cells with no ``ok``
    trial are grey. ``results`` is a table from :func:`run_sweep` or a results folder. ``log``: a
    logarithmic colour (or y) scale; default: when the values are positive and span more than
    :data:`LOG_SPAN` (residual vibration often spans decades across a gain grid).
    """
    import pandas as pd
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    table = results if isinstance(results, pd.DataFrame) else read_results(results)
    if not len(table):
        raise SpacebotError("the results table is empty: run the sweep first")
    if agg not in ("mean", "median", "min", "max"):
        raise SpacebotError(f"unknown aggregate {agg!r}; choose one of mean, median, min, max")
    skip = {"trial", "hash", *META_COLUMNS}
    columns = [c for c in table.columns if c not in skip]
    for name, what in ((x, "axis"), (y, "axis"), (metric, "metric")):
        if name is not None and name not in table.columns:
            raise SpacebotError(_unknown(f"{what} column", name, columns))
    ok = table[table["status"] == STATUS_OK]
    n_failed = len(table) - len(ok)
    fig = Figure(figsize=(7.0, 5.0) if y else (7.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    xs = _sorted_unique(table[x])
    failed_note = f", {n_failed} failed" if n_failed else ""
    if y is None:
        grouped = ok.groupby(x)[metric]
        stat = grouped.agg(agg).reindex(xs)
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs)
        pos = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
        counts = grouped.size().reindex(xs).fillna(0).astype(int)
        if counts.max() > 1:
            lo, hi = grouped.min().reindex(xs), grouped.max().reindex(xs)
            ax.fill_between(pos, lo.to_numpy(float), hi.to_numpy(float), alpha=0.2, label="min-max")
            where = {v: p for v, p in zip(xs, pos, strict=True)}
            ax.plot(ok[x].map(where), ok[metric], ".", color="0.5", markersize=3, label="trials")
        ax.plot(pos, stat.to_numpy(float), "o-", label=agg)
        if _use_log(log, ok[metric].to_numpy(float)):
            ax.set_yscale("log")
        if not numeric:
            ax.set_xticks(pos, _labels(xs))
        ax.set(
            xlabel=x, ylabel=metric, title=f"{metric}: {agg} over {int(counts.max())} trial(s) per point{failed_note}"
        )
        ax.grid(True, alpha=0.3)
        ax.legend()
        return fig
    ys = _sorted_unique(table[y])
    pivot = ok.pivot_table(index=y, columns=x, values=metric, aggfunc=agg).reindex(index=ys, columns=xs)
    counts = ok.groupby([y, x]).size()
    tried = set(table.groupby([y, x]).size().index)
    values = pivot.to_numpy(dtype=float)
    missing = ~np.isfinite(values)
    import matplotlib as mpl

    cmap = mpl.colormaps["viridis"].with_extremes(bad="0.8")
    norm = LogNorm() if _use_log(log, values[~missing]) else None
    image = ax.imshow(np.ma.masked_array(values, missing), origin="lower", aspect="auto", cmap=cmap, norm=norm)
    ax.set_xticks(range(len(xs)), _labels(xs))
    ax.set_yticks(range(len(ys)), _labels(ys))
    if len(xs) * len(ys) <= 144:
        finite = values[~missing]
        lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 0.0)
        threshold = math.sqrt(lo * hi) if norm is not None else (lo + hi) / 2
        for i, j in itertools.product(range(len(ys)), range(len(xs))):
            if missing[i, j]:
                text, colour = ("failed" if (ys[i], xs[j]) in tried else ""), "black"
            else:
                text, colour = f"{values[i, j]:.3g}", "black" if values[i, j] > threshold else "white"
            ax.text(j, i, text, ha="center", va="center", fontsize=8, color=colour)
    fig.colorbar(image, ax=ax, label=f"{metric}{' (log scale)' if norm is not None else ''}")
    per_cell = int(counts.max()) if len(counts) else 0
    ax.set(xlabel=x, ylabel=y, title=f"{metric}: {agg} over {per_cell} trial(s) per cell{failed_note}")
    return fig


def plot_path(out: str | Path, *, x: str, metric: str, y: str | None = None) -> Path:
    """The default file of a sweep picture in DIR: ``<metric>_vs_<x>[_<y>].png``."""
    return Path(out) / f"{metric}_vs_{x}{'_' + y if y else ''}.png"


class _SweepModule(types.ModuleType):
    """Makes ``spacebot.analysis.sweep(spec, out)`` the same as :func:`run_sweep` (the module stays a module)."""

    def __call__(
        self, spec: SweepSpec | str | Path | Mapping[str, Any], out: str | Path | None = None, **kw: Any
    ) -> Any:
        return run_sweep(spec, out, **kw)


sys.modules[__name__].__class__ = _SweepModule
