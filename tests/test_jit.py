"""The numba layer: one notice on stderr when spacebot's kernels are compiled (a cache miss)."""

from __future__ import annotations

import numpy as np
import pytest
from numba.core import event

from spacebot._jit import _CompileNotice, bound


def _compile_event(dispatcher: object) -> event.Event:
    return event.Event("numba:compile", event.EventStatus.START, data={"dispatcher": dispatcher})


def test_compile_notice_is_said_once_and_only_for_spacebot(capsys: pytest.CaptureFixture[str]) -> None:
    notice = _CompileNotice()
    notice.notify(_compile_event(object()))  # someone else's function: nothing said
    assert capsys.readouterr().err == ""
    notice.notify(_compile_event(bound))
    notice.notify(_compile_event(bound))
    err = capsys.readouterr().err
    assert err.count("numba is compiling") == 1 and "once per installation" in err


def test_bound_clips_in_place_like_np_clip_and_keeps_nan() -> None:
    x = np.array([-3.0, -0.5, 0.0, 0.7, 2.5, np.nan, np.inf, -np.inf])
    expected = np.clip(x, -1.0, 1.0)
    bound(x, 1.0)
    np.testing.assert_array_equal(x, expected)  # NaN in the same place, the rest at ±1 or unchanged
