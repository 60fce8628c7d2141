"""Warnings of one category shown the command line's way: one ``spacebot: warning:`` line on stderr each."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


@contextmanager
def warnings_as_lines(kind: type[Warning]) -> Iterator[None]:
    """Within the block, every ``kind`` warning is printed as ``spacebot: warning: ...`` (each time it is
    raised); other warnings are shown as before."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", kind)
        shown = warnings.showwarning

        def show(message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
            if issubclass(category, kind):
                print(f"spacebot: warning: {message}", file=sys.stderr, flush=True)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield
