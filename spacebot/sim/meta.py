"""What a trial log records besides its arrays: the config, the robot's URDF and joint roles, the engine.

:class:`TrialMeta` is frozen and checks its field types when it is built, however it is built. It is
stored in the log's ``.npz`` as one strict-JSON object, one key per field (:meth:`TrialMeta.to_json_dict`),
and read back by :meth:`TrialMeta.from_json_dict`, which takes a log of any spacebot version:

- a key this version does not know (an older or newer log's) is ignored, also inside ``config``;
- a key the log lacks takes the field's default, listed below (``complete`` True, ``config`` None: the
  log does not say which config it ran, ``mode_frequency_hz`` None);
- JSON holds no NaN or inf: a non-finite float is written ``null`` and read back as NaN (the config's
  infinite limits are written ``"inf"`` by :func:`~spacebot.sim.config.to_dict` and read back as inf);
- a value of the wrong type is a :class:`MetaError` naming the key.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, Union, cast, get_args, get_origin, get_type_hints

from spacebot.errors import ParameterError, SpacebotError
from spacebot.sim.config import RootJoint, TrialConfig, from_dict, to_dict

EngineName = Literal["compiled", "python"]
"""The engine a trial ran on: the C++ loop or the Python reference loop (:data:`spacebot.sim.engine.ENGINES`)."""


class MetaError(SpacebotError, TypeError):
    """A :class:`TrialMeta` field has a value of the wrong type; the message names the key."""


@dataclass(frozen=True)
class TrialMeta:
    """The metadata of one trial log; every field has a default, for logs that lack it.

    Attributes:
        config: the trial's :class:`~spacebot.sim.config.TrialConfig`; None when the log does not record it.
        urdf: the URDF text the plant was simulated with; ``""`` when not recorded.
        arm_joints: the manipulator's joint names, in the order of the ``phi_m`` columns.
        appendage_joints: the plant's appendage (virtual) joint names, in the order of the ``phi_f`` columns.
        model_appendage_joints: the appendage joints of the controller's model (one virtual joint, eq. 1-3, on
            the beam plant; the plant's own otherwise).
        appendage_stiffness: the plant's K of eq. (5) [N m/rad] over ``appendage_joints``: one value per joint
            where each joint has its own spring, else the matrix's rows (the beam plant's coupled chain).
        appendage_damping: the plant's D of eq. (5) [N m s/rad], the same way.
        model_rate_map: T, the controller's model's φ̇_f from the plant's, T φ̇_f (rows: ``model_appendage_joints``,
            columns: ``appendage_joints``): the identity where the plant is the model, the chain's root spring
            moment over K_f on the beam plant; empty when not recorded.
        end_point_frame: the Pinocchio frame of the end point x_e (default ``"end_point"``).
        root: the base's root joint, ``"free-flyer"`` (default) or ``"planar"``.
        mode_frequency_hz: the appendage's first mode at the initial pose [Hz]; None when not recorded
            (a non-finite value is written ``null``, so it reads back as None).
        task_rows: the rows of the 6-D end-point twist the controller tracks (0-2 linear, 3-5 angular);
            empty when not recorded.
        panels: the solar panels' names, one per ``tip_deflection`` column of a servicer; empty for
            the paper's robot.
        measured_appendage_joints: the appendage joints the F/T sensors read, one per ``tau_ft`` column.
        engine: ``"compiled"`` or ``"python"``; None when not recorded.
        spacebot_version: the version that wrote the log; ``""`` when not recorded.
        complete: False for a trial that was interrupted (Ctrl-C) or diverged (default True).
        error: why an incomplete trial stopped (``"interrupted"``, ``"diverged at step k ..."``), else None.

    Raises:
        MetaError: a field of the wrong type (a list is accepted for a tuple and stored as one, an int
            for a float).
    """

    config: TrialConfig | None = None
    urdf: str = ""
    arm_joints: tuple[str, ...] = ()
    appendage_joints: tuple[str, ...] = ()
    model_appendage_joints: tuple[str, ...] = ()
    appendage_stiffness: tuple[float, ...] | tuple[tuple[float, ...], ...] = ()
    appendage_damping: tuple[float, ...] | tuple[tuple[float, ...], ...] = ()
    model_rate_map: tuple[tuple[float, ...], ...] = ()
    end_point_frame: str = "end_point"
    root: RootJoint = "free-flyer"
    mode_frequency_hz: float | None = None
    task_rows: tuple[int, ...] = ()
    panels: tuple[str, ...] = ()
    measured_appendage_joints: tuple[str, ...] = ()
    engine: EngineName | None = None
    spacebot_version: str = ""
    complete: bool = True
    error: str | None = None

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = _checked(f.name, _HINTS[f.name], getattr(self, f.name))
            object.__setattr__(self, f.name, value)

    def to_json_dict(self) -> dict[str, Any]:
        """The meta as plain data for strict JSON: one key per field, a non-finite float as None."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["config"] = None if self.config is None else to_dict(self.config)
        return cast(dict[str, Any], _plain(out))

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> TrialMeta:
        """The meta of plain data written by :meth:`to_json_dict` of any version (see the module's rules).

        Raises:
            MetaError: a key has a value of the wrong type, or ``config`` is not a valid config (the
                message names the key).
        """
        kwargs = {name: _from_plain(name, _HINTS[name], data[name]) for name in _HINTS if name in data}
        return cls(**kwargs)


_HINTS: dict[str, Any] = get_type_hints(TrialMeta)


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _from_plain(key: str, hint: Any, value: Any) -> Any:
    """JSON data as the field's type wants it: null as NaN where a float is meant, the config built."""
    if hint is float:
        return math.nan if value is None else value
    if _holds_floats(hint) and isinstance(value, list):
        return _nan_for_null(value)
    if key == "config" and value is not None:
        if not isinstance(value, dict):
            raise MetaError(f"meta key 'config' is {_shown(value)}, not a table of the trial's config")
        try:
            return from_dict(TrialConfig, _known_keys(TrialConfig, value))
        except ParameterError as exc:
            raise MetaError(f"meta key 'config' does not fit this version's TrialConfig: {exc}") from exc
    return value


def _holds_floats(hint: Any) -> bool:
    """Whether ``hint`` is a tuple of floats, a matrix of them, or a union of such."""
    if get_origin(hint) in (Union, types.UnionType):
        return any(_holds_floats(h) for h in get_args(hint))
    if get_origin(hint) is tuple:
        item = get_args(hint)[0]
        return item is float or _holds_floats(item)
    return False


def _nan_for_null(value: list[Any]) -> list[Any]:
    """A JSON list (of lists) with every null read back as NaN."""
    return [_nan_for_null(v) if isinstance(v, list) else (math.nan if v is None else v) for v in value]


def _known_keys(cls: type, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` without the keys the config dataclass ``cls`` (and its sections) does not have."""
    hints = get_type_hints(cls)
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key not in hints:
            continue
        hint = hints[key]
        out[key] = (
            _known_keys(cast(type, hint), value)
            if dataclasses.is_dataclass(hint) and isinstance(value, dict)
            else value
        )
    return out


def _shown(value: Any) -> str:
    text = repr(value)
    return f"{text[:60]}… ({type(value).__name__})" if len(text) > 60 else f"{text} ({type(value).__name__})"


def _checked(key: str, hint: Any, value: Any) -> Any:
    """``value`` if it is of type ``hint`` (a list stored as a tuple, an int as a float), else MetaError."""
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):
        if value is None and type(None) in get_args(hint):
            return None
        choices = [h for h in get_args(hint) if h is not type(None)]
        for choice in choices[:-1]:  # the alternatives in order; the last one's error is the message
            try:
                return _checked(key, choice, value)
            except MetaError:
                pass
        hint = choices[-1]
        origin = get_origin(hint)
    if origin is Literal:
        if isinstance(value, str) and value in get_args(hint):
            return value
        raise MetaError(f"meta key {key!r} is {_shown(value)}, not one of {', '.join(get_args(hint))}")
    if origin is tuple:
        item = get_args(hint)[0]
        if get_origin(item) is tuple:  # a matrix: rows of numbers
            if not isinstance(value, list | tuple):
                raise MetaError(f"meta key {key!r} is {_shown(value)}, not a list of rows")
            return tuple(_checked(f"{key}[{i}]", item, row) for i, row in enumerate(value))
        if not isinstance(value, list | tuple):
            raise MetaError(f"meta key {key!r} is {_shown(value)}, not a list of {item.__name__}")
        out = tuple(_scalar(item, v) for v in value)
        if _WRONG in out:
            i = out.index(_WRONG)
            raise MetaError(f"meta key {key!r} holds {_shown(value[i])} at index {i}, not {item.__name__}")
        return out
    out = _scalar(hint, value)
    if out is _WRONG:
        raise MetaError(f"meta key {key!r} is {_shown(value)}, not {hint.__name__}")
    return out


_WRONG = object()
"""What :func:`_scalar` returns for a value of the wrong type."""


def _scalar(hint: type, value: Any) -> Any:
    """``value`` as ``hint`` (bool, int and float kept apart), or :data:`_WRONG`."""
    if hint is bool:
        return value if isinstance(value, bool) else _WRONG
    if isinstance(value, bool):
        return _WRONG
    if hint is int:
        return int(value) if isinstance(value, numbers.Integral) else _WRONG
    if hint is float:
        return float(value) if isinstance(value, numbers.Real) else _WRONG
    return value if isinstance(value, hint) else _WRONG
