"""The live trainer every lesson page reuses: train in the background while the learner watches.

One ``Trainer`` per browser session and page lives in ``st.session_state`` (never in
``st.cache_resource``: that is shared by every user). Train starts a worker thread that
calls ``trainer.run(budget_s=CHUNK_S)`` over and over, a fragment that redraws the
metrics every ``run_every`` seconds, and a fragment per ``Drawing`` of the page that
redraws its charts every ``Drawing.every_s`` seconds. Plotly redrawing a chart costs the
browser up to 0.1 s and the server's Python a few ms to send, CPU the trainer shares on
a small machine: charts that change slowly belong in a slower drawing. Drawing and
training take turns on the run's lock, so the charts never see half an update.

Pause stops the worker after its chunk; Step trains one fixed chunk in the script itself
(and is what AppTest presses: fragments do not tick there); Reset builds a fresh trainer.
A worker stops when its tab disconnects (closed), or when its page has not drawn for
``ORPHAN_S`` seconds (a tab the browser put to sleep, or a server too busy to draw: with
a class of learners the pages keep refreshing, and each trainer trains as fast as its
page can watch); the page starts it again when it draws. Training does not wait for the
browser: a browser that draws slowly (but at least once every ``ORPHAN_S`` seconds) gets
fewer drawings, not less training. Knob changes reach the running agent through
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

    def render(trainer):  # drawn under the metrics, every DRAW_S seconds while training
        st.plotly_chart(viz.returns_chart(trainer.history), key="dqn.returns")

    if config is not None:
        live_trainer("dqn", build, config, render, settings={"environment": env_id})

A page with charts that change at different paces passes ``Drawing``s instead, drawn in
order: ``[Drawing(returns, 1.0), Drawing(diagnostics, 2.0)]``.

The metrics are labelled **Env steps**, **Episodes**, **Last episode return** and
**Eval return**; the buttons have keys ``<key>.train``, ``<key>.pause``, ``<key>.step``
and ``<key>.reset``. ``live_run(key)`` gives the page's ``LiveRun`` (trainer, running,
error) outside the panel; ``session_memo(key, token, make, min_interval_s)`` keeps a
costly drawing (an episode's replay) across redraws until ``token`` changes, and
``live_chart(key, token, make)`` does the same for a plotly chart.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any, NamedTuple, TypeVar

import streamlit as st
from streamlit.runtime import Runtime
from streamlit.runtime.scriptrunner import get_script_run_ctx

from ddpg_core.config import structural_changes
from ddpg_core.trainer import Trainer, set_torch_threads, solve_threshold
from ddpg_core.ui.widgets import label

set_torch_threads(1)  # small networks: one intra-op thread is fastest, and sessions share cores
_LOG = logging.getLogger(__name__)
CHUNK_S = 0.05  # one chunk of a worker; its run's lock is free for the page between chunks
DRAW_S = 1.0  # while training, a plain render redraws this often (a Drawing sets its own)
# A worker whose page has not drawn for this long stops until the next drawing: a tab the
# browser put to sleep, or a server so busy that its pages cannot draw (drawing goes first).
ORPHAN_S = 3.0
# Server-wide, at most one worker per core trains at a time, so that with a class of
# learners the pages' own drawing and the buttons still get the CPU.
_TRAINING_SLOTS = threading.BoundedSemaphore(os.cpu_count() or 1)

T = TypeVar("T")
Build = Callable[[Any], Trainer]
Render = Callable[[Trainer], None]


class Drawing(NamedTuple):
    """A part of a page drawn from its trainer: again every ``every_s`` s while training."""

    render: Render
    every_s: float = DRAW_S


@dataclass
class LiveRun:
    """What one page keeps in one browser session."""

    trainer: Trainer | None
    config: Any
    settings: dict[str, Any] = field(default_factory=dict)
    running: bool = False
    notice: str = ""  # said once, after a knob change rebuilt the trainer
    error: str = ""  # why the last build, chunk or drawing failed
    # The worker trains, the page draws, and Streamlit may start a session's next run
    # before the last one has stopped: whoever touches the trainer holds this lock (the
    # page through ``turn()``).
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    page_waiting: threading.Event = field(default_factory=threading.Event, repr=False)
    worker: threading.Thread | None = field(default=None, repr=False)
    drawn_at: float = field(default_factory=time.monotonic)  # the page last drew this run
    session_id: str | None = None  # the browser session that started the worker

    @contextlib.contextmanager
    def turn(self) -> Iterator[None]:
        """Hold the lock for the page; a worker lets a waiting page in before its next chunk
        (a plain lock goes straight back to the thread that has just released it)."""
        self.page_waiting.set()
        with self.lock:
            self.page_waiting.clear()
            yield


def live_trainer(
    key: str,
    build: Build,
    config: Any,
    render: Render | Sequence[Drawing] = (),
    *,
    settings: Mapping[str, Any] | None = None,
    run_every: float = 0.5,
    step_size: int = 200,
) -> Trainer | None:
    """Buttons, metrics and ``render(trainer)`` for the page's trainer; returns that trainer.

    ``key`` names the trainer (unique per page). ``build(config)`` makes a Trainer.
    ``settings``: anything besides the config whose change needs a new run, by the name a
    learner knows it ({"environment": env_id}). While training, the metrics redraw every
    ``run_every`` seconds (0.5: twice a second) and ``render`` every ``DRAW_S`` seconds, or
    each ``Drawing`` at its own pace (charts cost the browser far more than metrics;
    ``live_chart`` keeps the ones that did not change); Step runs ``step_size`` env steps.
    Even a run of the metrics alone costs this machine's browser ~0.1 s of its main thread
    on a long lesson (``bench/page_speed.py --profile``), so none ticks faster than 0.5 s.
    """
    run = _sync(key, build, config, dict(settings or {}))
    if run.notice:
        st.info(run.notice, icon=":material/restart_alt:")
        run.notice = ""
    _controls(key, run, build, step_size)
    ticking = run.running
    st.fragment(_panel, run_every=run_every if ticking else None)(key, ticking)
    for drawing in [Drawing(render)] if callable(render) else render:
        every = drawing.every_s if ticking else None
        st.fragment(_drawing, run_every=every)(key, drawing.render)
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


def live_chart(key: str, token: Hashable, make: Callable[[], Any]) -> None:
    """``st.plotly_chart(make())``, the figure made again only when ``token`` (what it
    shows: a count of episodes, of evaluations...) changes. The browser redraws a chart
    only when its figure changed, at up to 0.1 s a chart here, so a page redrawing many
    charts keeps the ones that did not change as they are."""
    st.plotly_chart(session_memo(key, token, make), key=key)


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
        with run.turn():  # the worker takes pending knobs at the start of its next chunk
            _guard(run, "Could not apply that setting", lambda: run.trainer.set_config(config))
    return run


def _restart_notice(changed: list[str]) -> str:
    return (
        f"You changed {' and '.join(changed)}, which cannot change inside a running agent: a "
        "fresh agent was built and training starts again from step 0."
    )


def _rebuild(run: LiveRun, build: Build) -> None:
    with run.turn():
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


# ------------------------------------------------------------------- worker
def _ensure_worker(run: LiveRun) -> None:
    """While ``run.running``, a worker thread trains it (started again if it stopped)."""
    if run.running and not (run.worker and run.worker.is_alive()):
        ctx = get_script_run_ctx()
        run.session_id = ctx.session_id if ctx else None
        run.worker = threading.Thread(
            target=_train_while_running, args=(run,), name="live-trainer", daemon=True
        )
        run.worker.start()


def _watched(run: LiveRun) -> bool:
    """Someone may still be looking: the tab is connected and its page drew lately."""
    if time.monotonic() - run.drawn_at > ORPHAN_S:
        return False
    if run.session_id is None or not Runtime.exists():
        return True
    return Runtime.instance().is_active_session(run.session_id)


def _train_while_running(run: LiveRun) -> None:
    """The worker: chunk after chunk, until paused, diverged, failed or unwatched."""
    while run.running and _watched(run):
        while run.page_waiting.is_set():  # the page draws first
            time.sleep(0.001)
        with _TRAINING_SLOTS, run.lock:
            trainer = run.trainer
            if not run.running or trainer is None:
                return
            _guard(run, "Training stopped", partial(trainer.run, budget_s=CHUNK_S))
            run.running = run.running and not trainer.diverged


# ------------------------------------------------------------------ buttons
def _train(run: LiveRun) -> None:
    run.running, run.error, run.drawn_at = True, "", time.monotonic()
    _ensure_worker(run)


def _pause(run: LiveRun) -> None:
    run.running = False


def _step(run: LiveRun, step_size: int) -> None:
    run.error = ""
    with run.turn():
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
def _panel(key: str, ticking: bool) -> None:
    """The first fragment: errors and metrics, every ``run_every`` s while ticking."""
    run = live_run(key)
    run.drawn_at = time.monotonic()
    _ensure_worker(run)
    if run.error:
        st.error(run.error)
    with run.turn():
        _status(run)
    if ticking and not run.running:
        st.rerun()  # paused, diverged or failed: a full rerun stops the timers, frees Train


def _drawing(key: str, render: Render) -> None:
    """A fragment per Drawing: the page's charts, every ``Drawing.every_s`` s while ticking."""
    run = live_run(key)
    with run.turn():
        if run.trainer is None:
            return
        known = run.error
        _guard(run, "Could not draw the charts", lambda: render(run.trainer))
    if run.error != known:  # a new failure: the panel above has drawn already
        st.error(run.error)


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
