"""The trial's setup computes its small matrices on one BLAS thread (spacebot.sim._blas), so that no BLAS worker
is left spinning beside the loop that follows, and gives the BLAS libraries their threads back after it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from threadpoolctl import threadpool_info

import spacebot
from spacebot.sim._blas import one_blas_thread
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, with_overrides


def _blas_threads() -> list[int]:
    return [int(lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_one_blas_thread_inside_and_the_threads_back_after() -> None:
    before = _blas_threads()
    assert before, "no BLAS library seen"
    with one_blas_thread():
        assert _blas_threads() == [1] * len(before)
    assert _blas_threads() == before


def test_the_beam_plants_exact_flow_is_computed_on_one_thread(
    robot: spacebot.SpaceRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[list[int]] = []
    expm = scipy.linalg.expm

    def counting_expm(a: np.ndarray) -> np.ndarray:
        seen.append(_blas_threads())
        return expm(a)

    monkeypatch.setattr(scipy.linalg, "expm", counting_expm)
    before = _blas_threads()
    config = with_overrides(TrialConfig(), {"plant.appendage": "beam", "duration_s": 0.1})
    build_trial(config, robot, "compiled")
    assert seen and all(threads == [1] * len(before) for threads in seen), seen
    assert _blas_threads() == before
