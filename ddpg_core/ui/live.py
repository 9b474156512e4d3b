"""The live trainer every lesson page reuses: buttons, metrics and the page's charts, redrawn
while a worker process trains (``ddpg_core.serve.live_run``, ``ddpg_core.serve.pool``). One
run per browser session and page, in ``st.session_state``.

Usage, on a lesson page::

    import streamlit as st
    from ddpg_core import viz
    from ddpg_core.agents import get_algo
    from ddpg_core.trainer import recipe
    from ddpg_core.ui import Knob, knob_widgets, live_trainer, make_config

    env_id = st.sidebar.selectbox("Environment", ["Pendulum-v1"])
    with st.sidebar:
        changes = knob_widgets(get_algo("dqn").config(), [Knob("gamma", 0.8, 0.999, 0.001)], "dqn")
    config = make_config("dqn", **changes)  # None, with an st.error, if a value is invalid

    # build(config), in a worker process: again on Reset and when a structural knob changes
    build = recipe("dqn", env_id, seed=0, eval_every=1000, eval_episodes=5)

    def render(trainer):  # drawn under the metrics, every DRAW_S seconds while training
        st.plotly_chart(viz.returns_chart(trainer.history), key="dqn.returns")

    if config is not None:
        live_trainer("dqn", build, config, render, settings={"environment": env_id})

Charts that change at different paces: pass ``[Drawing(returns, 1.0), Drawing(more, 2.0)]``.
The metrics are **Env steps**, **Episodes**, **Last episode return** and **Eval return**; the
buttons' keys ``<key>.train``, ``.pause``, ``.step`` and ``.reset``; ``live_run(key)`` gives
the page's ``LiveRun``. What a redraw costs: BENCHMARKS.md, "What the live trainer's redraws
cost".
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal, NamedTuple

import streamlit as st

from ddpg_core.config import structural_changes
from ddpg_core.evaluation import solve_threshold
from ddpg_core.serve import snapshot
from ddpg_core.serve.live_run import Build, Connected, LiveRun, pages_present
from ddpg_core.serve.pool import SLICE_S
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.ui.streamlit_private import session_connected, session_id
from ddpg_core.ui.widgets import label

DRAW_S = 1.0  # while training, a plain render redraws this often (a Drawing sets its own)
PAGES_AT_FULL_PACE = 12  # training pages the server redraws at their own pace (server_pace)
PACES = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)  # how much slower pages redraw under load
PANEL_PACE_MAX = 2.0  # the metrics slow down at most this much (a redraw every second)

Render = Callable[[TrainerView], None]


class Drawing(NamedTuple):
    """A part of a page drawn from its trainer: again every ``every_s`` s while training."""

    render: Render
    every_s: float = DRAW_S


@dataclass(frozen=True)
class Button:
    """One of the live trainer's buttons; its widget key is ``<live key>.<key>``."""

    label: str
    key: str
    icon: str  # a Material Symbols name
    help: str
    on_click: Callable[..., None]
    args: tuple[Any, ...] = ()
    disabled: bool = False
    kind: Literal["primary", "secondary"] = "secondary"


def live_trainer(
    key: str,
    build: Build,
    config: Any,
    render: Render | Sequence[Drawing] = (),
    *,
    settings: Mapping[str, Any] | None = None,
    run_every: float = 0.5,
    step_size: int = 200,
) -> TrainerView | None:
    """Buttons, metrics and ``render(view)`` for the page's trainer; returns the page's view.

    ``key`` names the trainer (unique per page). ``build(config)`` makes a Trainer in a
    worker process (``trainer.recipe``), and a view here (``TrainerView``) that ``render`` draws.
    ``settings``: anything besides the config whose change needs a new run, by the name a
    learner knows it ({"environment": env_id}). While training, the metrics redraw every
    ``run_every`` seconds (0.5: twice a second) and ``render`` every ``DRAW_S`` seconds, or
    each ``Drawing`` at its own pace (charts cost the browser far more than metrics;
    ``live_chart`` keeps the ones that did not change); Step runs ``step_size`` env steps.
    Even a run of the metrics alone costs this machine's browser ~0.1 s of its main thread
    on a long lesson (``bench/page_speed.py --profile``), so none ticks faster than 0.5 s.
    """
    run, notice = _sync(key, build, config, dict(settings or {}))
    if notice:
        st.info(notice, icon=":material/restart_alt:")
    button_row(key, _buttons(run, build, step_size))
    ticking, pace = run.running, server_pace()
    panel_every = run_every * min(pace, PANEL_PACE_MAX)  # the metrics are cheap to redraw
    st.fragment(_panel, run_every=panel_every if ticking else None)(key, ticking, pace)
    for drawing in [Drawing(render)] if callable(render) else render:
        every = drawing.every_s * pace if ticking else None
        st.fragment(_drawing, run_every=every)(key, drawing.render)
    return run.view


def live_run(key: str) -> LiveRun | None:
    """The page's LiveRun, if ``live_trainer`` made one in this session."""
    return st.session_state.get(_state_key(key))


# ------------------------------------------------------------------- state
def _state_key(key: str) -> str:
    return f"live_trainer.{key}"


def _sync(key: str, build: Build, config: Any, settings: dict[str, Any]) -> tuple[LiveRun, str]:
    """Create the run, hand live knobs to it, or rebuild it when a structural knob changed;
    with what to tell the learner about a restart ("" if nothing)."""
    run = live_run(key)
    if run is None:
        run = LiveRun(config, settings, owner=session_owner())
        run.rebuild(build)
        st.session_state[_state_key(key)] = run
        return run, ""
    # a changed setting (environment, preset...) explains the config fields it changed too
    changed = [n for n, v in settings.items() if run.settings.get(n) != v] or [
        label(n) for n in structural_changes(run.config, config)
    ]
    run.settings = settings
    if not changed and run.view is not None:
        run.set_config(config)  # the worker takes pending knobs at the start of its next chunk
        return run, ""
    had_progress = run.view is not None and run.view.steps > 0
    run.config = config
    run.rebuild(build)
    return run, _restart_notice(changed) if changed and had_progress else ""


def _restart_notice(changed: list[str]) -> str:
    return (
        f"You changed {' and '.join(changed)}, which cannot change inside a running agent: a "
        "fresh agent was built and training starts again from step 0."
    )


def session_owner() -> str | None:
    """This browser session's id: what the trainer pool counts a learner's runs by."""
    return session_id()


def tab_connected() -> Connected:
    """Whether this script's browser tab is still connected (always, outside a server)."""
    session = session_id()
    return (lambda: True) if session is None else session_connected(session)


# ------------------------------------------------------------------ buttons
def _buttons(run: LiveRun, build: Build, step_size: int) -> tuple[Button, ...]:
    stuck = (run.view is None or run.view.diverged or not run.alive
             or run.view.steps >= snapshot.MAX_STEPS)  # fmt: skip
    return (
        Button("Train", "train", "play_arrow",
               "Train continuously, redrawing the charts as it goes (up to "
               f"{snapshot.MAX_STEPS:,} env steps, the most one agent trains on this server).",
               run.start, (tab_connected(),), disabled=stuck or run.running, kind="primary"),
        Button("Pause", "pause", "pause", "Stop after the current chunk; nothing is lost.",
               run.pause, disabled=not run.running),
        Button("Step", "step", "skip_next",
               f"Train exactly {step_size} environment steps, then stop.",
               run.step, (step_size,), disabled=stuck or run.running),
        Button("Reset", "reset", "restart_alt",
               "Throw this agent away and start again from random weights.", run.reset, (build,)),
    )  # fmt: skip


def button_row(key: str, buttons: Sequence[Button]) -> None:
    """The buttons side by side, each with the key ``<key>.<button key>``."""
    for col, b in zip(st.columns(len(buttons)), buttons, strict=True):
        col.button(
            b.label, key=f"{key}.{b.key}", icon=f":material/{b.icon}:", on_click=b.on_click,
            args=b.args, disabled=b.disabled, type=b.kind, help=b.help, width="stretch",
        )  # fmt: skip


# -------------------------------------------------------------------- panel
def server_pace() -> float:
    """How much slower than their own pace the pages redraw now: one of ``PACES``.

    The web server draws every learner's page in one process (one core at most). At full
    pace each training page costs it ~4 % of a core (bench/ws_load.py, BENCHMARKS.md); near
    a whole core, Streamlit starts the next run of a fragment before the last one's output
    was sent, drops that output, and the class stops seeing redraws. So with more than
    ``PAGES_AT_FULL_PACE`` learners on the server, every page redraws proportionally less
    often. A page takes its pace when it runs in full (on Train, for one); it is not
    re-timed later, since re-timing every page at once is the very burst to avoid.
    """
    ratio = pages_present() / PAGES_AT_FULL_PACE
    return next((p for p in PACES if ratio <= p), PACES[-1])


def _panel(key: str, ticking: bool, pace: float) -> None:
    """The first fragment: errors and metrics, every ``run_every`` s while ticking."""
    run = live_run(key)
    run.drawn(tab_connected())
    with run.turn() as trainer:
        if run.error:
            st.error(run.error)
        turn_line(run)
        _status(trainer)
    if ticking and pace > 1:
        st.caption(
            f"{pages_present()} learners' pages are open on this server: to keep every page "
            f"responsive, the charts redraw {pace:g} times less often than usual."
        )
    if ticking and not run.running:
        st.rerun()  # paused, diverged or failed: a full rerun stops the timers, frees Train


def _drawing(key: str, render: Render) -> None:
    """A fragment per Drawing: the page's charts, every ``Drawing.every_s`` s while ticking."""
    run = live_run(key)
    with run.turn() as trainer:
        if trainer is None:
            return
        known = run.error
        run.guard("Could not draw the charts", partial(render, trainer))
    if run.error != known:  # a new failure: the panel above has drawn already
        st.error(run.error)


def turn_line(run: LiveRun) -> None:
    """While the run shares its trainer with others, whose turn it is: one line that stays
    in place, so the page does not jump at each turn."""
    if not (run.running and run.position is not None and run.sharing > 1):
        return
    if run.position:
        st.caption(
            f":material/hourglass_top: **Waiting for a free trainer: {run.position} ahead of "
            f"you.** Agents take turns of {SLICE_S:.0f} s on this server's trainers; yours "
            "keeps its place, its settings and what it has learned."
        )
    else:
        others = run.sharing - 1
        who = "1 other agent takes" if others == 1 else f"{others} other agents take"
        st.caption(
            f":material/play_arrow: **Training now.** {who} turns of {SLICE_S:.0f} s with "
            "yours on this trainer, so the charts pause while they train."
        )


def _solved(trainer: TrainerView) -> None:
    """When the run first solved its task, and, if the latest evaluation has fallen below
    the threshold again, that it has lost it since."""
    solved, threshold = trainer.solved_eval(), solve_threshold(trainer.env_id)
    if solved is None:
        return
    st.success(
        f"Solved at step {solved['step']:,}: the greedy policy's mean return reached "
        f"{solved['return_mean']:.0f} (at least {threshold:.0f}) "
        f"after {solved['wall_s']:.1f} s of training.",
        icon=":material/check_circle:",
    )
    last = trainer.history.evals[-1]
    if last["return_mean"] < threshold:
        st.warning(
            f"Lost since: the latest evaluation, at step {last['step']:,}, returned "
            f"{last['return_mean']:.0f}, below the line again. An agent can lose a policy it "
            "has found; keep training to see whether it finds it again.",
            icon=":material/trending_down:",
        )


def _status(trainer: TrainerView | None) -> None:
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
    _solved(trainer)
    if trainer.steps >= snapshot.MAX_STEPS:
        st.caption(
            f"Training stopped at {snapshot.MAX_STEPS:,} env steps, the most one agent trains "
            "on this server. Reset to start a new agent."
        )
    warmup = trainer.config.learning_starts
    if trainer.steps < warmup:
        kept = "to fill the replay buffer" if trainer.config.replay else "(there is no replay)"
        st.caption(
            f"The first {warmup:,} steps use uniformly random actions {kept}; "
            "learning starts after them."
        )
