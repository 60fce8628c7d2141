"""``run_trial(config)``: set a trial up and run it on the compiled engine or the Python reference loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from spacebot.errors import SpacebotError
from spacebot.model.robot import SpaceRobot
from spacebot.signals import signals_deferred
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig
from spacebot.sim.engine import compiled_unsupported, default_engine, resolve_engine, run_compiled
from spacebot.sim.loop import run_python
from spacebot.sim.meta import EngineName
from spacebot.sim.robots import TrialRobots
from spacebot.sim.setup import Progress
from spacebot.sim.trial import Trial, TrialInterrupted


def run_trial(
    config: TrialConfig | None = None,
    *,
    engine: str | None = None,
    robot: SpaceRobot | None = None,
    robots: TrialRobots | None = None,
    progress: Progress | None = None,
    observer: Callable[[float, np.ndarray], None] | None = None,
) -> Trial:
    """Run one trial and return its log.

    Args:
        config: the trial (default: the paper's simultaneous-control experiment).
        engine: ``"compiled"`` (the C++ loop of :mod:`spacebot.sim.engine`) or ``"python"`` (the
            readable reference); default: compiled when the extension is built and supports the
            trial (:func:`spacebot.sim.engine.compiled_unsupported`), else python.
        robot: the robot ``config.robot`` names, already loaded (saves re-parsing in sweeps);
            ``config.robot`` still selects the task rows and the defaults.
        robots: the trial's robots already built from ``config`` (:func:`spacebot.sim.robots.trial_robots`: the
            plant's, the controller's model, the model with its error), e.g. by a caller that draws the plant too.
        progress: called as ``progress(done, total)`` every 250 steps or so.
        observer: called as ``observer(t, q)`` with the plant's state (e.g. a live viewer): after
            every step with the python engine, after every chunk of
            :data:`spacebot.sim.engine.CHUNK_STEPS` steps with the compiled one.

    Raises:
        TrialDiverged: NaN or exploding state; ``exc.trial`` holds the log up to that step.
        TrialInterrupted: Ctrl-C (or SIGTERM under :func:`spacebot.signals.stop_signals_as_interrupt`);
            ``exc.trial`` holds the log so far (``meta.complete`` False), or the whole log (``meta.complete`` True)
            when the signal came after the last step.
        TypeError: ``config`` is not a :class:`TrialConfig` (a dict, a path…: build one with
            ``TrialConfig(...)``, :func:`~spacebot.sim.config.load_config` or
            :func:`~spacebot.sim.config.from_dict`).
        SpacebotError: an unknown engine, ``engine="compiled"`` when the extension is not built, or
            ``engine="compiled"`` for a trial it does not support (a 3-D servicer, the observer).
    """
    if config is None:
        config = TrialConfig()
    elif not isinstance(config, TrialConfig):
        raise TypeError(
            f"run_trial expects a TrialConfig (or None for the default), got {type(config).__name__}: "
            f"{config!r:.80}; build one with TrialConfig(...), load_config(path), from_dict(TrialConfig, data) "
            "or with_overrides(TrialConfig(), {...})"
        )
    requested = None if engine is None else resolve_engine(engine)
    setup = build_trial(config, robot, requested or "python", robots=robots)
    unsupported = compiled_unsupported(setup)
    chosen: EngineName
    if requested is None:
        chosen = "python" if unsupported else default_engine()
    elif requested == "compiled" and unsupported:
        raise SpacebotError(
            f"the compiled engine does not support this trial: {unsupported}; run it with engine='python' "
            "(or leave the engine unset: the Python engine is then picked)"
        )
    else:
        chosen = requested
    setup.meta = replace(setup.meta, engine=chosen)
    try:
        if chosen == "python":
            run_python(setup, progress, observer)
        else:
            run_compiled(setup, progress, observer)
    except KeyboardInterrupt:
        setup.meta = replace(setup.meta, complete=False, error="interrupted")
        raise TrialInterrupted(setup.trial()) from None
    try:
        if progress is not None:
            progress(setup.n_rows - 1, setup.n_rows - 1)
        return setup.trial()
    except KeyboardInterrupt:  # the trial has finished simulating: it is handed over, complete, to be saved
        with signals_deferred():
            finished = setup.trial()
        raise TrialInterrupted(finished) from None
