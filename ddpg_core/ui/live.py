"""The live trainer every lesson page reuses: train in small chunks while the learner watches.

One ``Trainer`` per browser session and page lives in ``st.session_state`` (never in
``st.cache_resource``: that is shared by every user). Train switches on a fragment that
trains a chunk and then redraws, tick after tick. A chunk lasts ``budget_s`` seconds
or ends at the next evaluation, whichever comes first, so a new evaluation (and the
moment a task is solved) is on screen at once. ``run_every`` is shorter than a tick:
the browser asks again while a tick runs, and Streamlit runs the next tick as soon as
this one ends, so the trainer idles only while the page draws. Pause switches it off;
Step trains one fixed chunk (and is what AppTest presses: fragments do not tick there);
Reset builds a fresh trainer. Knob changes reach the running agent through
``trainer.set_config``; changing a structural knob (network size, buffer,
environment...) builds a fresh trainer and says so with an ``st.info``. A diverged run
shows ``history.reason`` in an ``st.error``; any other failure becomes an ``st.error``
too, never a traceback.

Usage, on a lesson page::

    import streamlit as st
    from ddpg_core import viz
    from ddpg_core.agents import get_algo
    from ddpg_core.trainer import Trainer
    from ddpg_core.ui import Knob, knob_widgets, live_trainer, make_config

    env_id = st.sidebar.selectbox("Environment", ["Pendulum-v1"])
    with st.sidebar:
        changes = knob_widgets(get_algo("dqn").config(), [Knob("gamma", 0.8, 0.999, 0.001)], "dqn")
    config = make_config("dqn", **changes)  # None, with an st.error, if a value is invalid

    def build(cfg):  # called again on Reset and when a structural knob changes
        return Trainer("dqn", cfg, env_id, seed=0, eval_every=1000, eval_episodes=5)

    def render(trainer):  # drawn under the metrics after every tick
        st.plotly_chart(viz.returns_chart(trainer.history), key="dqn.returns")

    if config is not None:
        live_trainer("dqn", build, config, render, settings={"environment": env_id})

The metrics are labelled **Env steps**, **Episodes**, **Last episode return** and
**Eval return**; the buttons have keys ``<key>.train``, ``<key>.pause``, ``<key>.step``
and ``<key>.reset``. ``live_run(key)`` gives the page's ``LiveRun`` (trainer, running,
error) outside the panel; ``session_memo(key, token, make, min_interval_s)`` keeps a
costly drawing (an episode's replay) across ticks until ``token`` changes.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import streamlit as st

from ddpg_core.config import structural_changes
from ddpg_core.trainer import Trainer, set_torch_threads, solve_threshold
from ddpg_core.ui.widgets import label

set_torch_threads(1)  # small networks: one intra-op thread is fastest, and sessions share cores
_LOG = logging.getLogger(__name__)

T = TypeVar("T")
Build = Callable[[Any], Trainer]
Render = Callable[[Trainer], None]


@dataclass
class LiveRun:
    """What one page keeps in one browser session."""

    trainer: Trainer | None
    config: Any
    settings: dict[str, Any] = field(default_factory=dict)
    running: bool = False
    notice: str = ""  # said once, after a knob change rebuilt the trainer
    error: str = ""  # why the last build, tick or drawing failed
    # Streamlit may start a session's next run before the last one reaches a point where
    # it can stop, so two threads can share this run: only one trains or draws at a time.
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)


def live_trainer(
    key: str,
    build: Build,
    config: Any,
    render: Render | None = None,
    *,
    settings: Mapping[str, Any] | None = None,
    budget_s: float = 0.4,
    run_every: float = 0.1,
    step_size: int = 200,
) -> Trainer | None:
    """Buttons, metrics and ``render(trainer)`` for the page's trainer; returns that trainer.

    ``key`` names the trainer (unique per page). ``build(config)`` makes a Trainer.
    ``settings``: anything besides the config whose change needs a new run, by the name a
    learner knows it ({"environment": env_id}). Each tick trains for at most ``budget_s``
    seconds (0.4 s, plus drawing: at least two refreshes a second) and the browser asks
    for one every ``run_every`` seconds; Step runs ``step_size`` env steps.
    """
    run = _sync(key, build, config, dict(settings or {}))
    if run.notice:
        st.info(run.notice, icon=":material/restart_alt:")
        run.notice = ""
    _controls(key, run, build, step_size)
    st.fragment(_panel, run_every=run_every if run.running else None)(key, render, budget_s)
    return run.trainer


def live_run(key: str) -> LiveRun | None:
    """The page's LiveRun, if ``live_trainer`` made one in this session."""
    return st.session_state.get(_state_key(key))


def session_memo(
    key: str, token: Hashable, make: Callable[[], T], min_interval_s: float = 0.0
) -> T:
    """``make()``, made again only when ``token`` changes, and then at most once every
    ``min_interval_s`` seconds (per session). For drawings that cost more than a tick
    allows or must not restart too often, e.g. a replay of the latest episode."""
    slot = f"session_memo.{key}"
    held = st.session_state.get(slot)  # (token, made at, value)
    now = time.monotonic()
    if held is None or (held[0] != token and now - held[1] >= min_interval_s):
        held = st.session_state[slot] = (token, now, make())
    return held[2]


# ------------------------------------------------------------------- state
def _state_key(key: str) -> str:
    return f"live_trainer.{key}"


def _sync(key: str, build: Build, config: Any, settings: dict[str, Any]) -> LiveRun:
    """Create the run, hand live knobs to it, or rebuild it when a structural knob changed."""
    run = live_run(key)
    if run is None:
        run = LiveRun(None, config, settings)
        _rebuild(run, build)
        st.session_state[_state_key(key)] = run
        return run
    # a changed setting (environment, preset...) explains the config fields it changed too
    changed = [n for n, v in settings.items() if run.settings.get(n) != v] or [
        label(n) for n in structural_changes(run.config, config)
    ]
    run.config, run.settings = config, settings
    if changed or run.trainer is None:
        had_progress = run.trainer is not None and run.trainer.steps > 0
        _rebuild(run, build)
        if changed and had_progress:
            run.notice = _restart_notice(changed)
    elif run.trainer.config != config:
        _guard(run, "Could not apply that setting", lambda: run.trainer.set_config(config))
    return run


def _restart_notice(changed: list[str]) -> str:
    return (
        f"You changed {' and '.join(changed)}, which cannot change inside a running agent: a "
        "fresh agent was built and training starts again from step 0."
    )


def _rebuild(run: LiveRun, build: Build) -> None:
    run.trainer, run.error = None, ""
    run.trainer = _guard(run, "Could not start training", lambda: build(run.config))
    if run.trainer is None:
        run.running = False


def _guard(run: LiveRun, what: str, action: Callable[[], Any]) -> Any:
    """Run ``action``; on any exception keep its message in ``run.error``, pause, return None."""
    try:
        return action()
    except Exception as err:  # the page boundary: a learner sees a message, not a traceback
        _LOG.exception("%s", what)
        run.error, run.running = f"{what}: {err}", False
        return None


# ------------------------------------------------------------------ buttons
def _train(run: LiveRun) -> None:
    run.running, run.error = True, ""


def _pause(run: LiveRun) -> None:
    run.running = False


def _step(run: LiveRun, step_size: int) -> None:
    run.error = ""
    with run.lock:
        if run.trainer is not None:
            _guard(run, "Training stopped", lambda: run.trainer.run(steps=step_size))


def _reset(run: LiveRun, build: Build) -> None:
    run.running = False
    _rebuild(run, build)


def _controls(key: str, run: LiveRun, build: Build, step_size: int) -> None:
    stuck = run.trainer is None or run.trainer.diverged
    cols = st.columns(4)
    buttons = (
        ("Train", "play_arrow", _train, (run,), stuck or run.running, "primary"),
        ("Pause", "pause", _pause, (run,), not run.running, "secondary"),
        ("Step", "skip_next", _step, (run, step_size), stuck or run.running, "secondary"),
        ("Reset", "restart_alt", _reset, (run, build), False, "secondary"),
    )
    helps = {
        "Train": "Train continuously, redrawing the charts as it goes.",
        "Pause": "Stop after the current chunk; nothing is lost.",
        "Step": f"Train exactly {step_size} environment steps, then stop.",
        "Reset": "Throw this agent away and start again from random weights.",
    }
    for col, (name, icon, callback, args, disabled, kind) in zip(cols, buttons, strict=True):
        col.button(
            name, key=f"{key}.{name.lower()}", icon=f":material/{icon}:", on_click=callback,
            args=args, disabled=disabled, type=kind, help=helps[name], width="stretch",
        )  # fmt: skip


# -------------------------------------------------------------------- panel
def _panel(key: str, render: Render | None, budget_s: float) -> None:
    """The fragment: one training chunk when running, then metrics and the page's drawing."""
    run = live_run(key)
    was_running = run.running
    errors = st.container()
    with run.lock:
        if run.running and run.trainer is not None:
            _guard(run, "Training stopped", lambda: _train_chunk(run.trainer, budget_s))
            run.running = run.running and not run.trainer.diverged
        _status(run)
        if run.trainer is not None and render is not None:
            _guard(run, "Could not draw the charts", lambda: render(run.trainer))
    if run.error:
        errors.error(run.error)
    if was_running and not run.running:
        st.rerun()  # a full rerun stops the timer and re-enables the Train button


def _train_chunk(trainer: Trainer, budget_s: float) -> None:
    """Train for ``budget_s`` seconds or up to the next evaluation, whichever comes first."""
    trainer.run(steps=trainer.eval_every - trainer.steps % trainer.eval_every, budget_s=budget_s)


def _status(run: LiveRun) -> None:
    trainer = run.trainer
    if trainer is None:
        return
    if trainer.diverged:
        st.error(trainer.history.reason, icon=":material/warning:")
    history = trainer.history
    last_ep = f"{history.episodes[-1]['return']:.1f}" if history.episodes else "–"
    last_eval = f"{history.evals[-1]['return_mean']:.1f}" if history.evals else "–"
    cols = st.columns(4)
    cols[0].metric("Env steps", f"{trainer.steps:,}")
    cols[1].metric("Episodes", len(history.episodes))
    cols[2].metric("Last episode return", last_ep, help="Undiscounted, with exploration noise")
    cols[3].metric("Eval return", last_eval, help="Mean over greedy episodes (no noise)")
    solved = trainer.solved_eval()
    if solved is not None:
        st.success(
            f"Solved at step {solved['step']:,}: the greedy policy's mean return reached "
            f"{solved['return_mean']:.0f} (at least {solve_threshold(trainer.env_id):.0f}) "
            f"after {solved['wall_s']:.1f} s of training.",
            icon=":material/check_circle:",
        )
    warmup = getattr(trainer.config, "learning_starts", 0)
    if trainer.steps < warmup:
        st.caption(
            f"The first {warmup:,} steps use random actions to fill the replay buffer; "
            "learning starts after them."
        )
