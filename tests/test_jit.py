"""The numba layer: one notice on stderr when spacebot's kernels are compiled (a cache miss)."""

from __future__ import annotations

import pytest
from numba.core import event

from spacebot._jit import _CompileNotice, bounded


def _compile_event(dispatcher: object) -> event.Event:
    return event.Event("numba:compile", event.EventStatus.START, data={"dispatcher": dispatcher})


def test_compile_notice_is_said_once_and_only_for_spacebot(capsys: pytest.CaptureFixture[str]) -> None:
    notice = _CompileNotice()
    notice.notify(_compile_event(object()))  # someone else's function: nothing said
    assert capsys.readouterr().err == ""
    notice.notify(_compile_event(bounded))
    notice.notify(_compile_event(bounded))
    err = capsys.readouterr().err
    assert err.count("numba is compiling") == 1 and "once per installation" in err
