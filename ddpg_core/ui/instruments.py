"""The look-inside instruments on a lesson page: one update with its numbers, the replay
buffer, and the agent's timeline.

``ddpg_core.instruments`` computes them where the trainer is (the worker process, through
``LiveRun.apply``, or the page's view); ``ddpg_core.viz.instruments`` draws them. Each
function here takes the page's live-trainer key and the view, so a page calls it from a
``Drawing``::

    Drawing(look_inside, LOOK_INSIDE_S)  # look_inside(trainer) calls one_update(...)
    agent, past = agent_at("ddpg", trainer)   # the slider "Show the agent at step ..."
"""

from __future__ import annotations

import copy
import weakref
from collections.abc import Callable

import numpy as np
import streamlit as st

from ddpg_core import viz
from ddpg_core.agents import DDPGAgent, DQNAgent
from ddpg_core.envs.views import STATE_AXES
from ddpg_core.instruments.replay import BufferView, buffer_view
from ddpg_core.instruments.timeline import AgentSnapshot, Timeline
from ddpg_core.instruments.update import do_one_update, last_update
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.ui.code import source_line
from ddpg_core.ui.live import live_run
from ddpg_core.ui.memo import session_memo
from ddpg_core.viz.instruments import transition_latex, update_equations, vector

# While training, the look-inside views redraw this often (a page's ``Drawing`` pace): the
# buffer's scatter costs the browser about 85 ms a draw (BENCHMARKS.md, "Looking inside").
LOOK_INSIDE_S = 6.0
# Each equation of an update, and the line of the agent's code that computes it.
UPDATE_CODE = {
    "actor-critic": {
        "target": (DDPGAgent.critic_target, "q_next = q_next_net("),
        "y": (DDPGAgent.critic_target, "return batch.reward"),
        "td": (DDPGAgent.critic_loss, "q = self.critic("),
        "loss": (DDPGAgent.critic_loss, "return ((y - q) ** 2).mean(), q"),
        "actor": (DDPGAgent.actor_loss, "return -self.critic(obs, self.actor(obs)).mean()"),
        "targets": (DDPGAgent.update_targets, "soft_update(self._targets"),
    },
    "dqn": {
        "target": (DQNAgent.td_target, "q_next = bootstrap_net("),
        "y": (DQNAgent.td_target, "return batch.reward"),
        "td": (DQNAgent.td_loss, "q = self.q_net(batch.obs)"),
        "loss": (DQNAgent.td_loss, "return F.smooth_l1_loss(q, y), q"),
        "greedy": (DQNAgent.act_batch, "argmax(dim=1)"),
        "targets": (DQNAgent.copy_target, "hard_update("),
    },
}
HARD_COPY = (DDPGAgent.update_targets, "hard_update(self._targets")
DQN_NOTES = {
    "target": "The bootstrap: the target network θ⁻'s best value at the next state, and the "
    "action that has it.",
    "td": "How far the network's $Q(s_i, a_i)$ is from its target $y_i$: the TD error $\\delta_i$.",
    "loss": "ℓ is the Huber loss: $\\tfrac12\\delta^2$ for $|\\delta| \\le 1$, "
    "$|\\delta| - \\tfrac12$ beyond, so a row with a large error pulls with its sign only "
    "(the DQN paper's error clipping). One gradient step on the mean moves $Q(s_i, a_i)$ "
    "towards $y_i$ (or, since all rows share the weights, sometimes away).",
    "targets": "How far θ⁻ trails θ, just before and just after the copy that ends the step "
    "every C env steps (a copy sets the distance to 0).",
}
ONLINE_BOOTSTRAP = (
    "The bootstrap: the online networks' own view of the next state (there are no target "
    "networks here, so every update moves its own target)."
)
ACTION_NOTE = {
    "actor-critic": "The action $a_i$ is the one stored: the actor's plus exploration noise "
    "(or a random one, during the warm-up).",
    "dqn": "The action $a_i$ is the torque of the bin taken, as stored: ε-greedy, or uniform "
    "at random during the warm-up.",
}
NOTES = {
    "target": "The bootstrap: the target networks' view of the next state (without target "
    "networks, the online ones).",
    "y": "$d_i = 1$ only where the episode terminated; a time limit still bootstraps.",
    "td": "How far the critic's $Q(s_i, a_i)$ is from its target $y_i$: the TD error $\\delta_i$.",
    "loss": "One gradient step on the mean over the whole minibatch moves $Q(s_i, a_i)$ "
    "towards $y_i$ (or, since all rows share the weights, sometimes away).",
    "actor": "The actor's gradient is the mean over the rows of "
    "$\\partial Q/\\partial a_i \\cdot \\nabla_\\theta \\mu(s_i)$, with the critic after its "
    "own step; Adam rescales the step. So $\\mu(s_i)$ follows its own row's slope only as "
    "far as the other rows pull the shared weights the same way.",
    "greedy": "The action the network prefers at $s_i$, before and after the step.",
    "targets": "How far the targets trail the online networks (actor's and critic's "
    "distances added), just before and just after their update at the end of the step. A "
    "soft update leaves exactly (1 − τ) of the distance; a copy leaves none. Try it: set "
    "τ = 1 in the sidebar and press Do one update.",
}


# --------------------------------------------------------------- one update
def one_update(
    key: str, trainer: TrainerView, env_id: str, action_value: Callable[[int], float] | None = None
) -> None:
    """ "One update, with its numbers": the last recorded update of the page's run (at a
    pause or a step), a row of its minibatch picked by the learner, each equation with
    that row's numbers beside the line that computes it, and "Do one update"."""
    run = live_run(key)
    st.markdown("##### One update, with its numbers")
    if run.running:
        st.caption("Pause, or press Step, to stop the clock and read one update's numbers.")
        return
    if st.button(
        "Do one update", key=f"{key}.one_update", icon=":material/exposure_plus_1:",
        disabled=trainer.steps == 0 or trainer.diverged or not run.alive,
        help="Exactly one gradient update on a fresh minibatch, with no environment step.",
    ):  # fmt: skip
        run.apply("Could not do one update", do_one_update)
        st.rerun()  # the whole page: the maps and charts show the updated networks too
    record = last_update(trainer)
    if record is None:
        st.caption(
            f"No update yet: learning starts after {trainer.config.learning_starts:,} random "
            "steps. Step past them (or press Do one update) to read one."
        )
        return
    _record_caption(record, trainer)
    i = _row(key, record)
    action = _action(record, i, action_value)
    st.latex(transition_latex(record.rows, i, action))
    st.caption(f"On this task $s = {STATE_AXES[env_id].observation}$. {ACTION_NOTE[record.kind]}")
    for name, latex in update_equations(record, i, action_value):
        left, right = st.columns([3, 2], vertical_alignment="center")
        left.latex(latex)
        left.caption(_note(record, name))
        code, where = source_line(*_code(record, name))
        right.code(code, language="python", wrap_lines=True)
        right.caption(where)


def _note(record, name: str) -> str:
    if (name, record.target_rule) == ("target", "none"):
        return ONLINE_BOOTSTRAP
    if record.kind == "dqn":
        return DQN_NOTES.get(name, NOTES[name])
    return NOTES[name]


def _code(record, name: str) -> tuple:
    if name == "targets" and record.target_rule == "copy every C" and record.kind != "dqn":
        return HARD_COPY
    return UPDATE_CODE[record.kind][name]


def _action(record, i: int, action_value) -> str:
    a = record.rows["action"][i]
    if record.kind == "dqn" and action_value is not None:
        return f"{action_value(int(a)):.3g}"
    return vector(a)


def _record_caption(record, trainer: TrainerView) -> None:
    config = trainer.config
    if record.extra:
        batch = "a fresh minibatch" if config.replay else "the last transition again (no replay)"
        how = f"a **Do one update**: {batch}, no environment step"
    else:
        k = config.updates_per_step
        which = "update" if k == 1 else f"last of the {k} updates"
        how = (
            f"the {which} of the last environment step (Pause ends with one more step, to "
            "record it)"
        )
    later = trainer.updates - record.update
    since = f" The run has made {later:,} updates since." if later else ""
    st.caption(
        f"Update {record.update:,}, at environment step {record.step:,}: {how}. Its minibatch "
        f"holds {_count(record.size, 'transition')}; γ = {record.gamma:g}.{since}{_bn(config)}"
    )


def _bn(config) -> str:
    if not getattr(config, "batch_norm", False):
        return ""
    return (
        " With batch normalisation the rows are coupled through the batch's statistics: "
        "∂Q/∂a is the gradient the actor's step used, and μ(s) and Q(s, a) after the step are "
        "read in evaluation mode."
    )


def _row(key: str, record) -> int:
    if record.size == 1:
        return 0
    worst = int(np.argmax(np.abs(record.rows["td"]))) + 1
    row = st.number_input(
        f"Row i of the minibatch (1 to {record.size})", 1, record.size, 1, key=f"{key}.row",
        help=f"Each row is one transition the update learned from. Row {worst} has the "
        "largest TD error |δ|.",
    )  # fmt: skip
    return int(row) - 1


# ---------------------------------------------------------- the replay buffer
def replay_contents(key: str, trainer: TrainerView, env_id: str) -> None:
    """A scatter of the stored states (a uniform sample of at most a few thousand), coloured
    by age or reward, the latest minibatch ringed, and the buffer's counts."""
    st.markdown("##### What the replay buffer holds")
    if not trainer.config.replay:
        st.caption("Replay is off: there is no buffer, only the transition just seen.")
        return
    if trainer.steps == 0:  # a new or loaded agent's buffer: empty (and no worker to ask yet)
        st.caption("The buffer fills from the first step on.")
        return
    run = live_run(key)
    token = (id(trainer), trainer.steps, trainer.updates)
    view = session_memo(
        f"{key}.buffer", token, lambda: run.apply("Could not read the replay buffer", buffer_view)
    )
    if view is None:
        st.caption("The buffer could not be read: see the message above.")
        return
    if view.size == 0:
        st.caption("The buffer fills from the first step on.")
        return
    by = st.radio("Colour by", ["age", "reward"], horizontal=True, key=f"{key}.buffer_colour")
    axes = STATE_AXES[env_id]
    colour = view.age if by == "age" else view.reward
    title = "age: transitions stored since" if by == "age" else "reward r"
    figure = viz.buffer_scatter(
        *axes.read(view.obs), colour, title, axes.read(view.batch_obs),
        (axes.x_title, axes.y_title), _buffer_title(view),
    )  # fmt: skip
    st.plotly_chart(figure, key=f"{key}.buffer_chart")
    st.caption(_buffer_caption(view, trainer))


def _buffer_title(view: BufferView) -> str:
    shown = f"a uniform sample of {len(view.obs):,}" if view.sampled else "all"
    return f"Stored states s: {shown} of {view.size:,}"


def _buffer_caption(view: BufferView, trainer: TrainerView) -> str:
    share = 100 * view.size / view.capacity
    warm = (
        f"{view.warmup:,} of them from the {trainer.config.learning_starts:,} random warm-up steps"
    )
    if view.dropped:
        full = (
            f"The buffer is **full**: every new transition pushes out the oldest, and "
            f"{view.dropped:,} have left so far, so no stored transition is older than "
            f"{view.capacity:,} steps (the top of the age scale)."
        )
    else:
        full = f"Nothing has been dropped yet: the buffer fills up after {view.capacity:,} steps."
    return (
        f"Holds {view.size:,} of {view.capacity:,} transitions ({share:.0f} %); {warm}. {full} "
        "Red rings: the states of the latest minibatch. Age counts the transitions stored "
        "after each one (0: the newest)."
    )


# ---------------------------------------------------------------- the timeline
def agent_at(key: str, trainer: TrainerView):
    """The slider "Show the agent at step ..." and what it picks: (agent, snapshot).

    The agent is the view's own (at "now", snapshot None) or a copy holding the weights
    of the latest snapshot at or before the slider's step. While training, the slider
    follows "now" unless the learner moved it. (A numeric slider: its value is a step, which
    stays meaningful as the range grows, where a select slider's would be a position.)
    """
    timeline, now = trainer.callback(Timeline), trainer.steps
    if timeline is None or not timeline.snapshots or timeline.steps[0] >= now:
        st.caption("The timeline keeps the agent at every evaluation: it starts at the first.")
        return trainer.agent, None
    widget, last_now = f"{key}.timeline", f"{key}.timeline.now"
    value = st.session_state.get(widget)
    if (
        value is None
        or value == st.session_state.get(last_now)
        or not (timeline.steps[0] <= value <= now)
    ):  # following "now" (or a new run)
        st.session_state[widget] = now
    st.session_state[last_now] = now
    picked = st.slider(
        "Show the agent at step …", timeline.steps[0], now, key=widget,
        help=f"Right end: the agent now (step {now:,}). Move it back to see the networks and "
        "the greedy episode of an earlier evaluation.",
    )  # fmt: skip
    st.caption(_timeline_caption(trainer))
    if picked == now:
        return trainer.agent, None
    snap = timeline.at(picked)
    return _past_agent(key, trainer, snap), snap


def _timeline_caption(trainer: TrainerView) -> str:
    timeline = trainer.callback(Timeline)
    spacing = "every evaluation" if timeline.every == 1 else f"one evaluation in {timeline.every}"
    return (
        f"The trainer keeps {_count(len(timeline.snapshots), 'snapshot')} of the networks (at "
        f"most {timeline.limit}: {spacing}, evenly thinned as training goes on, and the "
        f"newest), with each evaluation's first greedy episode: "
        f"{timeline.nbytes / 1e6:.1f} MB in the trainer's process, and as much in this page's."
    )


def _past_agent(key: str, trainer: TrainerView, snap: AgentSnapshot):
    """A copy of the view's agent (one per run: a new run gets a new copy) with the
    snapshot's weights."""
    slot = f"{key}.timeline.agent"
    held = st.session_state.get(slot)
    if held is None or held[0]() is not trainer:
        held = [weakref.ref(trainer), copy.deepcopy(trainer.agent), None]
        st.session_state[slot] = held
    if held[2] != snap.step:
        held[1].load_state_dict(snap.weights)
        held[2] = snap.step
    return held[1]


def greedy_replay(key: str, env_id: str, snap: AgentSnapshot | None, trainer: TrainerView) -> None:
    """The greedy episode of the picked snapshot as a GIF; at "now", the newest one's, once
    paused (while training, a new one every evaluation would cost more than it shows)."""
    if snap is None:
        timeline = trainer.callback(Timeline)
        if not (timeline and timeline.snapshots):
            return
        if live_run(key).running:
            st.caption("Move the slider back to replay the greedy policy of an evaluation.")
            return
        snap = timeline.snapshots[-1]
    gif, speed = session_memo(
        f"{key}.timeline.gif", (id(trainer), snap.step),
        lambda: viz.episode_gif(env_id, snap.episode, max_s=5.0),
    )  # fmt: skip
    faster = f", played {speed:.1f}× faster" if speed > 1.05 else ""
    st.image(gif, caption=f"The greedy policy at the evaluation of step {snap.step:,}, from the "
             f"first of its starts{faster} (mean return over all of them: "
             f"{snap.eval_return:.0f})")  # fmt: skip


def _count(n: int, thing: str) -> str:
    return f"1 {thing}" if n == 1 else f"{n:,} {thing}s"
