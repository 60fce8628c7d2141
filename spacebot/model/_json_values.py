"""The companion file's typed readers of JSON values: one per kind of value (a number, a whole number, a name, a
list of them, a matrix, a table of named keys), each error naming the key, what it takes and the value as written."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from spacebot.errors import URDFError

_T = TypeVar("_T")


@dataclass(frozen=True)
class _Kind(Generic[_T]):
    """A kind of JSON value a key takes: how it is said (one, many), which values are one, and their Python form."""

    one: str
    many: str
    accepts: Callable[[Any], bool]
    convert: Callable[[Any], _T]


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


_NUMBER = _Kind[float]("a finite number", "finite numbers", _is_number, float)
_WHOLE = _Kind[int]("a whole number", "whole numbers", lambda v: isinstance(v, int) and not isinstance(v, bool), int)
_NAME = _Kind[str]("a name in quotes", "names in quotes", lambda v: isinstance(v, str), str)
_TEXT = _Kind[str]("text in quotes", "texts in quotes", lambda v: isinstance(v, str), str)


def _shown(value: Any) -> str:
    """``value`` as the file writes it (``true``, ``null``, ``"12.5"``, ``[1, 2]``), shortened."""
    text = json.dumps(value, ensure_ascii=False)
    text = text if len(text) <= 60 else text[:57] + "..."
    kind = "a list " if isinstance(value, list) else "an object " if isinstance(value, dict) else ""
    return kind + text


def _wrong(
    what: str, expected: str, value: Any, position: int | None = None, kind: _Kind[Any] | None = None
) -> URDFError:
    """The error for ``value`` given where ``expected`` (of ``kind``) is due (``position``: its index in a list,
    said from 1), with a hint where the fix is plain: a number in quotes, a whole number with a decimal point."""
    where = "" if position is None else f" at position {position + 1}"
    hint = ""
    if kind in (_NUMBER, _WHOLE) and isinstance(value, str) and _is_number(_as_number(value)):
        hint = "; write numbers without quotes"
    elif kind is _WHOLE and isinstance(value, float) and value.is_integer():
        hint = "; write whole numbers without a decimal point"
    return URDFError(f"{what} must be {expected}, got {_shown(value)}{where}{hint}")


def _as_number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _one(kind: _Kind[_T], what: str, value: Any, note: str = "") -> _T:
    """``value`` as one value of ``kind`` (``note``: what it means, said after the kind)."""
    if not kind.accepts(value):
        raise _wrong(what, kind.one + note, value, kind=kind)
    return kind.convert(value)


def _many(kind: _Kind[_T], what: str, value: Any, note: str = "") -> tuple[_T, ...]:
    """``value`` as a list of values of ``kind``, each checked; the error says the first wrong one and where."""
    expected = f"a list of {kind.many}{note}"
    if not isinstance(value, list):
        raise _wrong(what, expected, value)
    for i, item in enumerate(value):
        if not kind.accepts(item):
            raise _wrong(what, expected, item, i, kind)
    return tuple(kind.convert(item) for item in value)


def _matrix(what: str, value: Any) -> tuple[tuple[float, ...], ...]:
    """``value`` as a matrix: a list of rows, each a list of finite numbers."""
    expected = "a list of rows, each a list of finite numbers"
    if not isinstance(value, list):
        raise _wrong(what, expected, value)
    for i, row in enumerate(value):
        if not isinstance(row, list):
            raise _wrong(what, expected, row, i)
    return tuple(_many(_NUMBER, f"row {i + 1} of {what}", row) for i, row in enumerate(value))


def _table(
    what: str, value: Any, required: Sequence[str] = (), optional: Sequence[str] = (), *, closed: bool = True
) -> dict[str, Any]:
    """``value`` as a JSON object; with keys named (``required``, ``optional``), each required key must be there,
    and no other key may be (unless ``closed`` is false: the file's top level keeps other keys as notes)."""
    if not isinstance(value, dict):
        raise _wrong(what, "an object ({...} of keys and values)", value)
    missing = [key for key in required if key not in value]
    if missing:
        raise URDFError(f"{what} has no {missing[0]} (it needs {', '.join(required)})")
    if closed and (required or optional):
        unknown = [key for key in value if key not in (*required, *optional)]
        if unknown:
            raise URDFError(
                f"{what} has an unknown key {unknown[0]!r}; its keys are {', '.join((*required, *optional))}"
            )
    return dict(value)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict, refusing a key given twice (``json`` would keep the last silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise URDFError(f"{key!r} is given twice in one table; give each key (each joint) once")
        out[key] = value
    return out
