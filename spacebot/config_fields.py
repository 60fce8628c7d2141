"""Config sections as frozen dataclasses that are valid by construction: the one validation mechanism of every
section of a trial, and their plain-data and TOML forms.

Every config validates itself when it is built (``__post_init__``), however it is built: directly
(``ControllerConfig(D_c=-5)``), from a TOML file (:func:`load_config`), from plain data
(:func:`from_dict`) or with dotted overrides (:func:`with_overrides`, the CLI's ``--set``). A bad value
raises :class:`~spacebot.errors.ParameterError` naming the dotted key (``controller.D_c``), the value
and what is accepted. The rules:

- kinds are ``Literal`` types; a near miss is answered with "did you mean ...?";
- numbers carry their interval in the field's metadata, written as in mathematics: ``[0, inf)`` is a
  finite number ≥ 0, ``(0, inf]`` also accepts inf (used where inf means "no limit", the servo's limits);
  NaN is never accepted;
- booleans are not numbers, ints are ints (``substeps = 2.0`` is refused), a vector is a sequence of the
  right length; ints are accepted where floats are meant and stored as floats.

:func:`from_dict` also rejects unknown keys (listing the valid ones) and reads the strings ``"inf"``
and ``"-inf"`` that :func:`to_dict` writes for infinite floats (JSON has no inf).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import itertools
import math
import numbers
import sys
import types
from collections.abc import Mapping
from dataclasses import field
from pathlib import Path
from typing import Any, ClassVar, Literal, TypeVar, Union, cast, get_args, get_origin, get_type_hints

import numpy as np

from spacebot.errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

INF = math.inf
T = TypeVar("T")


def num(
    default: float,
    lo: float,
    hi: float = INF,
    *,
    lo_open: bool = False,
    hi_open: bool | None = None,
    doc: str = "",
) -> Any:
    """A numeric field in [lo, hi] (``lo_open``/``hi_open``: the bound excluded); hi = inf is open unless
    ``hi_open=False`` says that inf itself is accepted ("no limit")."""
    if hi_open is None:
        hi_open = math.isinf(hi)
    return field(default=default, metadata={"range": (lo, hi, lo_open, hi_open), "doc": doc})


def _interval(f: dataclasses.Field[Any]) -> str:
    lo, hi, lo_open, hi_open = f.metadata["range"]
    text = [str(x) if isinstance(x, int) else f"{x:g}" for x in (lo, hi)]
    return f"{'(' if lo_open else '['}{text[0]}, {text[1]}{')' if hi_open else ']'}"


def _check_range(key: str, f: dataclasses.Field[Any], value: float) -> None:
    lo, hi, lo_open, hi_open = f.metadata["range"]
    below = value < lo or (lo_open and value == lo)
    above = value > hi or (hi_open and value == hi)
    if math.isnan(value) or below or above:
        finite = " (a finite number)" if math.isinf(hi) and hi_open else ""
        raise ParameterError(f"{key} = {value!r} is out of range; allowed: {_interval(f)}{finite}")


def did_you_mean(name: str, valid: list[str] | tuple[str, ...], spell: str = "{}") -> str:
    """`` (did you mean X?)`` for the valid name closest to ``name`` (a case-only difference first), or ""."""
    same = [v for v in valid if v.lower() == name.lower()]
    close = same or difflib.get_close_matches(name, valid, n=1)
    return f" (did you mean {spell.format(close[0])}?)" if close else ""


def _choice_error(key: str, value: str, choices: tuple[str, ...]) -> ParameterError:
    hint = did_you_mean(value, choices, "{!r}")
    return ParameterError(f"{key} = {value!r} is not allowed{hint}; choose one of {', '.join(choices)}")


def _toml_spelling(value: Any) -> str | None:
    """How ``value`` (a boolean or a number) is written in TOML, or None for other values."""
    if _is_bool(value):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        return repr(value)
    return None


def _quote_hint(key: str, value: Any, choices: tuple[str, ...] | None = None) -> str:
    """For a bare word that TOML read as a boolean or a number where a string is meant (``true``, ``1``):
    the hint to quote it, in a file and on the command line."""
    word = _toml_spelling(value)
    if word is None or (choices is not None and word not in choices):
        return ""
    return (
        f" ({word} unquoted is read as a {'boolean' if _is_bool(value) else 'number'}): write it in quotes, "
        f'{key.rsplit(".", 1)[-1]} = "{word}" in a file, --set \'{key}="{word}"\' on the command line'
    )


def _is_bool(value: Any) -> bool:
    return isinstance(value, bool | np.bool_)


def _as_float(key: str, value: Any) -> float:
    """``value`` as a float if it is a real number (not a boolean), else a ParameterError naming ``key``."""
    if not isinstance(value, numbers.Real) or _is_bool(value):
        raise ParameterError(f"{key} must be a number, got {value!r}")
    try:
        return float(value)
    except (OverflowError, ValueError, TypeError):  # an int beyond the float range
        raise ParameterError(f"{key} must be a number that fits a float, got {value!r}") from None


def _validated(key: str, f: dataclasses.Field[Any], hint: Any, value: Any) -> Any:
    """``value`` checked against the field's type and metadata and normalised (int → float, list → tuple)."""
    if get_origin(hint) is Literal:
        choices = cast(tuple[str, ...], get_args(hint))
        if not isinstance(value, str):
            raise ParameterError(
                f"{key} must be a string, one of {', '.join(choices)}; got {value!r}{_quote_hint(key, value, choices)}"
            )
        if value not in choices:
            raise _choice_error(key, value, choices)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(f"{key} must be a string, got {value!r}{_quote_hint(key, value)}")
        return value
    if hint is bool:
        if not _is_bool(value):
            raise ParameterError(f"{key} must be true or false, got {value!r}")
        return bool(value)
    if hint is int:
        if not isinstance(value, numbers.Integral) or _is_bool(value):
            raise ParameterError(f"{key} must be an integer, got {value!r}")
        value = int(value)
        _check_range(key, f, value)
        return value
    if hint is float:
        number = _as_float(key, value)
        _check_range(key, f, number)
        return number
    if get_origin(hint) in (types.UnionType, Union) and set(get_args(hint)) == {float, tuple[float, ...]}:
        if not isinstance(value, list | tuple | np.ndarray):
            number = _as_float(key, value)
            _check_range(key, f, number)
            return number
        if np.ndim(value) != 1 or len(value) == 0:
            raise ParameterError(f"{key} must be a number or a non-empty list of numbers, got {value!r}")
        ratios = tuple(_as_float(f"{key}[{i}]", v) for i, v in enumerate(value))
        for i, v in enumerate(ratios):
            _check_range(f"{key}[{i}]", f, v)
        return ratios
    if hint == tuple[int, ...]:
        if not isinstance(value, list | tuple | np.ndarray) or np.ndim(value) != 1:
            raise ParameterError(f"{key} must be a list of integers, got {value!r}")
        if not all(isinstance(v, numbers.Integral) and not _is_bool(v) for v in value):
            raise ParameterError(f"{key} must be a list of integers, got {value!r}")
        rows = tuple(int(v) for v in value)
        if any(r not in range(6) for r in rows) or any(b <= a for a, b in itertools.pairwise(rows)):
            raise ParameterError(
                f"{key} = {list(rows)} must be distinct rows of the end-point twist, 0-5 (x y z, then the rotations), "
                "in increasing order; [] keeps the robot's"
            )
        return rows
    if get_origin(hint) is tuple:
        n = len(get_args(hint))
        if not isinstance(value, list | tuple | np.ndarray) or np.ndim(value) != 1 or len(value) != n:
            raise ParameterError(f"{key} must be a list of {n} numbers, got {value!r}")
        try:
            items = [_as_float(key, v) for v in value]
        except ParameterError:
            items = []
        if len(items) != n or not all(math.isfinite(v) for v in items):
            raise ParameterError(f"{key} must be a list of {n} finite numbers, got {value!r}")
        return tuple(items)
    raise TypeError(f"no validation rule for {key}: {hint!r}")  # pragma: no cover (a new field's type)


@functools.cache
def type_hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls)


class Validated:
    """Validate and normalise every field of a frozen config dataclass when it is built.

    ``SECTION`` is the section's key in :class:`~spacebot.sim.config.TrialConfig` (``controller``…): errors name
    ``controller.D_c`` whether the config was built alone or from a file.
    """

    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        hints = type_hints(cast(type, type(self)))
        prefix = f"{self.SECTION}." if self.SECTION else ""
        for f in dataclasses.fields(cast(Any, self)):
            hint, value = hints[f.name], getattr(self, f.name)
            if dataclasses.is_dataclass(hint):
                if type(value) is not hint:
                    raise ParameterError(
                        f"{prefix}{f.name} must be a {cast(type, hint).__name__}, got {type(value).__name__}: {value!r}"
                    )
                continue
            normalised = _validated(prefix + f.name, f, hint, value)
            if normalised is not value:
                object.__setattr__(self, f.name, normalised)
        self._check()

    def _check(self) -> None:
        """Rules between fields (after each field is valid on its own)."""


def to_dict(config: Any) -> dict[str, Any]:
    """The config as plain data (for TOML-like files and the trial's ``meta``); inf is written ``"inf"``."""
    out = dataclasses.asdict(config)
    return cast(dict[str, Any], _plain(out))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def from_dict(cls: type[T], data: dict[str, Any], prefix: str = "") -> T:
    """Build (and so validate) the config dataclass ``cls`` from nested plain data; missing keys keep their
    defaults, unknown keys are refused with the list of valid ones."""
    if not isinstance(data, dict):
        raise ParameterError(f"{prefix.rstrip('.') or 'config'} must be a table, got {data!r}")
    hints = type_hints(cast(type, cls))
    names = {f.name for f in dataclasses.fields(cast(Any, cls))}
    unknown = sorted(set(data) - names, key=str)
    if unknown:
        where = f" in {prefix.rstrip('.')}" if prefix else ""
        hint = did_you_mean(str(unknown[0]), sorted(names), prefix + "{}")
        raise ParameterError(f"unknown key {prefix}{unknown[0]}{hint}; valid keys{where}: " + ", ".join(sorted(names)))
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        hint = hints[key]
        if dataclasses.is_dataclass(hint):
            kwargs[key] = from_dict(cast(type, hint), value, prefix=f"{prefix}{key}.")
        elif hint is float and isinstance(value, str) and value in ("inf", "-inf"):
            kwargs[key] = INF if value == "inf" else -INF
        else:
            kwargs[key] = value
    return cls(**kwargs)


def read_config_data(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """The plain data of a TOML file, not yet validated (see :func:`load_config`); ``what`` names it in errors."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"{what} not found: {path}")
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "TOML files are UTF-8: save it as UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path} is not valid TOML: {exc}") from exc


def flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested plain data as dotted keys, ``{"controller": {"D_c": 2}}`` → ``{"controller.D_c": 2}``."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def set_dotted(data: dict[str, Any], values: Mapping[str, Any], where: str | None = None) -> None:
    """Write each ``dotted.key: value`` of ``values`` into the nested ``data`` (a config's :func:`to_dict`);
    an unknown key is a ParameterError naming it (after ``where``, if given) with the valid keys there."""
    prefix = f"{where}: " if where else ""
    for dotted, value in values.items():
        node = data
        *parents, leaf = dotted.split(".")
        for part in parents:
            if not isinstance(node.get(part), dict):
                raise ParameterError(f"{prefix}unknown key {dotted}: {part!r} is not a section")
            node = node[part]
        if leaf not in node:
            hint = did_you_mean(leaf, sorted(node), ".".join([*parents, "{}"]))
            raise ParameterError(f"{prefix}unknown key {dotted}{hint}; valid keys here: {', '.join(sorted(node))}")
        node[leaf] = value
