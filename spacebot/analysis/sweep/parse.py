"""Reading a sweep spec's entries: the base trial, the grid and random axes, the metrics and the plot.

Each reader validates its entry on the base config before anything runs; its errors name the spec entry
and the config field. :func:`spacebot.analysis.sweep.spec.parse_spec` puts the entries together.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from spacebot.analysis.authority import AUTHORITY_METRIC_NAMES
from spacebot.analysis.metrics import TrialMetrics
from spacebot.analysis.sweep.axes import DISTRIBUTIONS, SEED_LIMIT, GridAxis, PlotSpec, RandomAxis, config_value
from spacebot.errors import ParameterError
from spacebot.sim.config import TrialConfig, flatten, from_dict, read_config_data, to_dict, with_overrides
from spacebot.sim.setup import default_config

METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TrialMetrics))
"""The metrics a spec keeps by default (the fields of :class:`spacebot.analysis.metrics.TrialMetrics`); it may
also name those of :data:`spacebot.analysis.authority.AUTHORITY_METRIC_NAMES` (γ along the log, slower)."""
SPEC_KEYS: tuple[str, ...] = ("base", "base_config", "grid", "keep_logs", "metrics", "name", "plot", "random")
RANDOM_OPTIONS: tuple[str, ...] = ("samples", "seed")
"""Keys of the ``[random]`` table that configure the sampler rather than name an axis."""
PLOT_KEYS: tuple[str, ...] = ("metric", "x", "y")


def unknown_name(kind: str, name: str, valid: Sequence[str]) -> str:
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


def parse_base(data: Mapping[str, Any], root: Path) -> tuple[TrialConfig, dict[str, Any]]:
    """The base trial: the robot's own defaults, then ``base_config``'s keys, then ``[base]``'s; and those
    keys (dotted, the later layer winning), for :meth:`spacebot.analysis.sweep.spec.SweepSpec.base_for`."""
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
    keys: dict[str, Any] = {}
    for _, layer in layers:
        keys.update(flatten(dict(layer)))
    return from_dict(TrialConfig, merged), keys


def _deep_update(target: dict[str, Any], update: Mapping[str, Any]) -> None:
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(target.get(key), dict):
            _deep_update(target[key], value)
        else:
            target[key] = value


def parse_grid(table: Any, base: TrialConfig) -> tuple[GridAxis, ...]:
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
        _check_axis_value(base, where, key, 0, hint=axis.range_hint)
        current = config_value(base, key)
        if isinstance(current, bool) or not isinstance(current, int):
            raise ParameterError(
                f"sweep spec {where}: {{random = N}} draws integer seeds but {key} is not an integer "
                "field; use {uniform = [lo, hi]}, {normal = [mu, sigma]} or {choice = [...]}"
            )
        _check_axis_value(base, where, key, SEED_LIMIT - 1, hint=axis.range_hint)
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


def parse_random(table: Any, base: TrialConfig) -> tuple[tuple[RandomAxis, ...], int, int]:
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


def parse_metrics(value: Any) -> tuple[str, ...]:
    if value is None:
        return METRIC_NAMES
    if not isinstance(value, list) or not value or not all(isinstance(m, str) for m in value):
        raise ParameterError(f"sweep spec metrics must be a non-empty list of metric names, got {value!r}")
    known = (*METRIC_NAMES, *AUTHORITY_METRIC_NAMES)
    for m in value:
        if m not in known:
            raise ParameterError(f"sweep spec metrics: {unknown_name('metric', m, known)}")
    if len(set(value)) != len(value):
        raise ParameterError("sweep spec metrics lists a metric twice")
    return tuple(value)


def parse_plot(value: Any, axes: Sequence[str], grid: Sequence[GridAxis], metrics: Sequence[str]) -> PlotSpec | None:
    if value is None:
        if not grid:
            return None
        return PlotSpec(x=grid[0].key, y=grid[1].key if len(grid) > 1 else None, metric=metrics[0])
    if not isinstance(value, dict):
        raise ParameterError(f"sweep spec [plot] must be a table with x, y (optional) and metric, got {value!r}")
    unknown = sorted(set(value) - set(PLOT_KEYS))
    if unknown:
        raise ParameterError(f"sweep spec plot: {unknown_name('key', unknown[0], PLOT_KEYS)}")
    for k in ("x", "y"):
        if k in value and value[k] not in axes:
            raise ParameterError(f"sweep spec plot.{k}: {unknown_name('axis', str(value[k]), axes)}")
    if "x" not in value:
        raise ParameterError("sweep spec plot needs x = one of the axes: " + ", ".join(axes))
    metric = value.get("metric", metrics[0])
    if metric not in metrics:
        raise ParameterError(f"sweep spec plot.metric: {unknown_name('metric', str(metric), metrics)}")
    return PlotSpec(x=value["x"], y=value.get("y"), metric=metric)
