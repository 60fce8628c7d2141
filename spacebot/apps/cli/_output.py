"""What every command's output shares: one ``spacebot: warning:`` line per warning, the undefined metrics said
once per reason, strict JSON files, and a stdout that outlives its reader."""

from __future__ import annotations

import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from spacebot.files import write_text_atomic


def warn(message: str) -> None:
    """One ``spacebot: warning:`` line on stderr."""
    print(f"spacebot: warning: {message}", file=sys.stderr, flush=True)


def warn_undefined(label: str, trial: Any, metrics: Any, only: Sequence[str] | None = None) -> None:
    """One warning per reason for the undefined metrics of ``trial`` (those in ``only``, if given): they are
    null / n/a, not numbers."""
    from spacebot.analysis.metrics import undefined_metric_reasons

    by_reason: dict[str, list[str]] = {}
    for name, why in undefined_metric_reasons(trial, metrics).items():
        if only is None or name in only:
            by_reason.setdefault(why, []).append(name)
    for why, names in by_reason.items():
        warn(f"{label}: {', '.join(names)} undefined (null in JSON, n/a in tables): {why}")


def json_number(value: float) -> float | None:
    """``value`` for strict JSON: None when it is not finite."""
    return value if math.isfinite(value) else None


def write_json(path: Path, doc: dict[str, Any]) -> None:
    """``doc`` as strict, indented JSON (a non-finite number is refused: give it as :func:`json_number`)."""
    write_text_atomic(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


class ClosedPipeTolerantStdout(io.TextIOBase):
    """stdout that, once its reader has gone (``spacebot compare | head``), drops what is written to it.

    The command then runs to its end (its files are all written) instead of stopping at the next print.
    """

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                self.stream.write(text)
            except BrokenPipeError:
                self.broken = True
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self.broken = True

    def isatty(self) -> bool:
        return not self.broken and bool(self.stream.isatty())

    def fileno(self) -> int:
        return int(self.stream.fileno())
