"""A sweep spec: a base trial config, grid axes and random axes over any config field, the metrics to keep.

See :mod:`spacebot.analysis.sweep` for the file format. The entries are read and validated by
:mod:`~spacebot.analysis.sweep.parse` (the axes are :mod:`~spacebot.analysis.sweep.axes`), before anything
runs; errors name the spec entry and the config field. Each trial is a :class:`SweepPoint`, keyed by
:func:`trial_hash` of its config.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spacebot._provenance import source_hash
from spacebot._version import __version__
from spacebot.analysis.sweep.axes import (  # the axes' names are importable from here too
    DISTRIBUTIONS,  # noqa: F401
    SEED_LIMIT,  # noqa: F401
    GridAxis,
    PlotSpec,
    RandomAxis,
    config_value,
)
from spacebot.analysis.sweep.parse import (  # and so are the readers' constants
    METRIC_NAMES,
    PLOT_KEYS,  # noqa: F401
    RANDOM_OPTIONS,  # noqa: F401
    SPEC_KEYS,
    parse_base,
    parse_grid,
    parse_metrics,
    parse_plot,
    parse_random,
    unknown_name,
)
from spacebot.errors import ParameterError
from spacebot.model.companion import companion_path
from spacebot.model.registry import robot_path
from spacebot.sim.config import TrialConfig, from_dict, read_config_data, to_dict, with_overrides
from spacebot.sim.setup import LOG_COLUMNS_BOUND, MAX_LOG_VALUES, check_log_size, default_config, robot_for

MAX_TRIALS = 1_000_000
"""A spec expanding to more trials than this is refused (split the campaign)."""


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
            where, hint = f"random.{r.key}", r.range_hint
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
    base, base_keys = parse_base(data, Path(root))
    grid = parse_grid(data.get("grid", {}), base)
    random, samples, seed = parse_random(data.get("random", {}), base)
    both = sorted({a.key for a in grid} & {a.key for a in random})
    if both:
        raise ParameterError(f"sweep spec: {both[0]} is both a grid and a random axis; keep one")
    metrics = parse_metrics(data.get("metrics"))
    keep_logs = data.get("keep_logs", False)
    if not isinstance(keep_logs, bool):
        raise ParameterError(f"sweep spec keep_logs must be true or false, got {keep_logs!r}")
    name = data.get("name", "sweep")
    if not isinstance(name, str):
        raise ParameterError(f"sweep spec name must be a string, got {name!r}")
    axes = [a.key for a in grid] + [a.key for a in random]
    plot = parse_plot(data.get("plot"), axes, grid, metrics)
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
