"""A sweep spec: a base trial config, grid axes and random axes over any config field, the metrics to keep.

See :mod:`spacebot.analysis.sweep` for the file format. Everything is validated here, before anything runs;
errors name the spec entry and the config field. Each trial is a :class:`SweepPoint`, keyed by
:func:`trial_hash` of its config.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spacebot._provenance import source_hash
from spacebot._version import __version__
from spacebot.analysis.authority import AUTHORITY_METRIC_NAMES
from spacebot.analysis.metrics import TrialMetrics
from spacebot.errors import ParameterError
from spacebot.model.companion import companion_path
from spacebot.model.registry import robot_path
from spacebot.sim.config import TrialConfig, flatten, from_dict, read_config_data, to_dict, with_overrides
from spacebot.sim.setup import LOG_COLUMNS_BOUND, MAX_LOG_VALUES, check_log_size, default_config, robot_for

METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TrialMetrics))
"""The metrics a spec keeps by default (the fields of :class:`spacebot.analysis.metrics.TrialMetrics`); it may
also name those of :data:`spacebot.analysis.authority.AUTHORITY_METRIC_NAMES` (γ along the log, slower)."""
SPEC_KEYS: tuple[str, ...] = ("base", "base_config", "grid", "keep_logs", "metrics", "name", "plot", "random")
RANDOM_OPTIONS: tuple[str, ...] = ("samples", "seed")
"""Keys of the ``[random]`` table that configure the sampler rather than name an axis."""
DISTRIBUTIONS: tuple[str, ...] = ("choice", "normal", "random", "uniform")
PLOT_KEYS: tuple[str, ...] = ("metric", "x", "y")
SEED_LIMIT = 2**31
"""``{random = N}`` draws N distinct integers in [0, SEED_LIMIT)."""
MAX_TRIALS = 1_000_000
"""A spec expanding to more trials than this is refused (split the campaign)."""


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
    base_keys: Mapping[str, Any] | None = None
    """The dotted config keys the spec sets itself (``base_config``'s, then ``[base]``'s), on top of the
    robot's defaults; a sweep over ``robot`` applies them to each robot's own defaults. None: ``base`` as given
    (each robot then gets ``base`` moved onto it, :func:`spacebot.sim.config.for_robot`)."""

    def base_for(self, robot: str) -> TrialConfig:
        """The base trial on robot ``robot``: that robot's defaults, then the spec's own keys."""
        if robot == self.base.robot:
            return self.base
        if self.base_keys is None:
            return with_overrides(self.base, {"robot": robot})
        return with_overrides(default_config(robot), {**self.base_keys, "robot": robot})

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

    def points(self, engine: str | None = None) -> list[SweepPoint]:
        """Every trial of the sweep, in a fixed order; every axis value validated on the base config; each keyed
        (:func:`trial_hash`) for the loop ``engine`` it runs on (``"compiled"``, ``"python"``, None: run_trial's
        choice).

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
        by_robot = "robot" in self.axes
        bases: dict[str, dict[str, Any]] = {}
        fingerprints: dict[str, str] = {}
        crossed = [a.key for a in self.grid] + [a.key for a in seeds]
        points: list[SweepPoint] = []
        seen: set[str] = set()
        for combo in itertools.product(*(range(len(columns[k])) for k in crossed)):
            for j in range(self.samples):
                chosen = [(k, columns[k][i]) for k, i in zip(crossed, combo, strict=True)]
                chosen += [(a.key, columns[a.key][j]) for a in sampled]
                plain_values = {k: plain for k, (_, plain) in chosen}
                start = base
                if by_robot:  # each robot starts from its own defaults
                    robot = str(plain_values["robot"])
                    if robot not in bases:
                        bases[robot] = to_dict(self.base_for(robot))
                    start = bases[robot]
                data = _with_plain(start, plain_values)
                if by_robot:
                    self._check_point(data, chosen)
                robot_name = str(data["robot"])
                if robot_name not in fingerprints:
                    fingerprints[robot_name] = robot_fingerprint(robot_name)
                digest = _trial_key(data, fingerprints[robot_name], engine)
                if digest in seen:
                    continue
                seen.add(digest)
                params = {k: _canonical(value) for k, (value, _) in chosen}
                points.append(SweepPoint(len(points), {k: params[k] for k in self.axes}, data, digest))
        self._check_log_sizes(points)
        return points

    def _check_point(self, data: dict[str, Any], chosen: list[tuple[str, tuple[Any, Any]]]) -> None:
        """Validate one trial's whole config (a sweep over robots: its values meet each robot's defaults)."""
        try:
            from_dict(TrialConfig, data)
        except ParameterError as exc:
            values = ", ".join(f"{k} = {plain!r}" for k, (_, plain) in chosen)
            raise ParameterError(f"sweep spec: the trial with {values}: {exc}") from None

    def _check_log_sizes(self, points: Sequence[SweepPoint]) -> None:
        """Refuse the spec if one of its trials would log more than the cap (:func:`spacebot.sim.setup.check_log_size`),
        naming the axes that set the trial's length; robots are loaded only for trials long enough to matter."""
        longest: dict[tuple[str, str], tuple[int, SweepPoint]] = {}
        for p in points:
            period, duration = float(p.config_data["control_period_s"]), float(p.config_data["duration_s"])
            rows = round(duration / period) + 1
            key = (str(p.config_data["robot"]), str(p.config_data["root"]))
            if rows * LOG_COLUMNS_BOUND > MAX_LOG_VALUES and rows > longest.get(key, (0, p))[0]:
                longest[key] = (rows, p)
        for _, p in longest.values():
            config = p.config
            try:
                check_log_size(config, robot_for(config))
            except ParameterError as exc:
                sizing = [k for k in ("duration_s", "control_period_s", "robot") if k in self.axes]
                where = ", ".join(f"{k} = {p.params[k]!r}" for k in sizing) or "[base]"
                raise ParameterError(f"sweep spec ({where}): {exc}") from None

    def _canonical(self, key: str, value: Any, where: str, hint: str = "") -> tuple[Any, Any]:
        """(the value as a validated config holds it, as plain data), or a ParameterError naming ``where``."""
        try:
            if key == "robot":
                if not isinstance(value, str):
                    raise ParameterError(f"robot must be a string, got {value!r}")
                config = self.base_for(value)
            else:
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


def trial_hash(config: TrialConfig, engine: str | None = None) -> str:
    """The key of a trial's results row: sha256 (hex) of everything that decides the result — the full
    trial config (canonical JSON), the contents of the robot's URDF and companion files
    (:func:`robot_fingerprint`), the loop ``engine`` it runs on (None: :func:`spacebot.sim.run.run_trial`'s
    choice), spacebot's version and the hash of its sources (:func:`spacebot._provenance.source_hash`). Editing
    the robot, switching the engine, upgrading spacebot or changing its code changes every key, so a rerun runs
    those trials again instead of reporting old rows as done."""
    return _trial_key(to_dict(config), robot_fingerprint(config.robot), engine)


def robot_fingerprint(robot: str) -> str:
    """sha256 (hex) of the bytes of robot ``robot``'s URDF and companion file (a registry name, a ``.urdf``
    file or ``""``); a file that cannot be read counts by its name and the reason (the trial then fails)."""
    digest = hashlib.sha256()
    try:
        urdf = robot_path(robot)
    except ParameterError as exc:
        return hashlib.sha256(f"unknown robot {robot!r}: {exc}".encode()).hexdigest()
    for path in (urdf, companion_path(urdf)):
        digest.update(path.name.encode() + b"\0")
        try:
            digest.update(path.read_bytes())
        except OSError as exc:
            digest.update(f"unreadable: {exc.strerror or exc}".encode())
        digest.update(b"\0")
    return digest.hexdigest()


def _trial_key(data: dict[str, Any], fingerprint: str, engine: str | None) -> str:
    return _data_hash(
        {
            "config": data,
            "engine": engine,
            "robot_files": fingerprint,
            "sources": source_hash(),
            "spacebot": __version__,
        }
    )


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


def _parse_base(data: Mapping[str, Any], root: Path) -> tuple[TrialConfig, dict[str, Any]]:
    """The base trial: the robot's own defaults, then ``base_config``'s keys, then ``[base]``'s; and those
    keys (dotted, the later layer winning), for :meth:`SweepSpec.base_for`."""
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
    known = (*METRIC_NAMES, *AUTHORITY_METRIC_NAMES)
    for m in value:
        if m not in known:
            raise ParameterError(f"sweep spec metrics: {unknown_name('metric', m, known)}")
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
        raise ParameterError(f"sweep spec: {unknown_name('entry', unknown[0], SPEC_KEYS)}")
    base, base_keys = _parse_base(data, Path(root))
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
    spec = SweepSpec(base, grid, random, samples, seed, metrics, keep_logs, plot, name, base_keys)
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
