"""Lesson 5: SARSA beside Q-learning on the cliff gridworld, then tabular Q-learning on a
binned pendulum, the table drawn as it fills in."""

import numpy as np
import streamlit as st

from ddpg_core import results, viz
from ddpg_core.agents import QLearningAgent, QLearningConfig, get_algo
from ddpg_core.config import field_help
from ddpg_core.course import number
from ddpg_core.envs import action_values, state_grid
from ddpg_core.evaluation import solve_threshold
from ddpg_core.experiments.dp import crossing_row
from ddpg_core.labs import probe
from ddpg_core.results.qlearning import cart_sentence, pendulum_sentence
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.tabular.control import (
    CLIFF,
    MAX_EPISODES,
    MAX_WORK,
    ControlConfig,
    QLearning,
    Sarsa,
    TDControl,
    cliff_world,
    epsilon_greedy,
    side_by_side,
)
from ddpg_core.trainer import Trainer, recipe
from ddpg_core.ui import (
    Knob,
    equation_beside_code,
    knob_widgets,
    live_trainer,
    make_config,
    seed_input,
    show_source,
)
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.experiment import experiments_section
from ddpg_core.ui.links import link_choice, link_number, settings_link
from ddpg_core.viz.control import SMOOTH

require_app_navigation()

ENV_ID = "Pendulum-v1"
BIN_OPTIONS = (5, 9, 15, 21, 31, 41)
KNOBS = (
    Knob("alpha", 0.01, 1.0, 0.01),
    Knob("gamma", options=(0.5, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995)),
    Knob("epsilon_start", 0.0, 1.0, 0.05),
    Knob("epsilon_end", 0.0, 1.0, 0.01),
    Knob("epsilon_decay_steps", options=(1_000, 10_000, 50_000, 100_000, 300_000)),
    Knob("n_action_bins", options=(2, 3, 5, 7, 9, 11)),
)
GROWTH_MARKS = {2: "pendulum (θ, θ̇)", 4: "cart-pole", 9: "MuJoCo double pendulum"}
STEP_SIZE = 1_000  # env steps per press of Step, and the worked example's update
CONTROL_HELP = field_help(ControlConfig)


def minus(x: float, form: str = ".1f") -> str:
    """A number with a true minus sign."""
    return f"{x:{form}}".replace("-", "−")


st.title(f"{number('q')} · Q-learning: a table of values")
st.markdown(
    "Q-learning (Watkins, 1989) is **value-based**: instead of learning a policy directly it "
    "learns how good every action is in every state, and then acts by picking the best one. "
    "Here those values sit in a **table**, one number per state and action."
)

# ====================================================== first, on the gridworld
st.header("First, on the gridworld")
st.markdown(
    f"Lesson {number('td')}'s TD(0) learned the values $V(s)$ of a fixed policy, one step at "
    "a time: it moved $V(S_t)$ toward the target $R_{t+1} + \\gamma V(S_{t+1})$. To "
    "*improve* a policy without the model, learn action values $Q(s, a)$ instead: acting "
    "greedily on $V$ needs the model $p$ to look one step ahead (lesson "
    f"{number('dp')}'s $Q = R + \\gamma P V$), acting greedily on $Q$ needs only "
    "$\\arg\\max_a Q(s, a)$. The same TD update, applied to $Q(S_t, A_t)$, is **SARSA**, "
    "named after the five things one update uses, $S_t, A_t, R_{t+1}, S_{t+1}, A_{t+1}$ "
    "(Sutton and Barto, 2018, eq. 6.7):"
)
st.latex(
    r"Q(S_t, A_t) \leftarrow Q(S_t, A_t) + \alpha\,\big[\,R_{t+1} + "
    r"\gamma\, Q(S_{t+1}, A_{t+1}) - Q(S_t, A_t)\,\big]"
)
st.markdown(
    "$A_{t+1}$ is the action the agent really takes next. **Q-learning** (eq. 6.8) puts the "
    "value of the best next action in its place, whatever the agent does next:"
)
st.latex(
    r"Q(S_t, A_t) \leftarrow Q(S_t, A_t) + \alpha\,\big[\,R_{t+1} + "
    r"\gamma\, \max_a Q(S_{t+1}, a) - Q(S_t, A_t)\,\big]"
)
st.markdown(
    "Where $S_{t+1}$ is terminal nothing follows, and both targets are just $R_{t+1}$. Both "
    f"learners act **ε-greedily** on their own Q, as lesson {number('rl')}'s bandit did: "
    "with probability ε a random action (each of the four alike), otherwise one of the "
    "best by Q (ties broken at random).\n\n"
    "- **SARSA is on-policy**: it learns the values of the policy it follows, its random "
    "ε-steps included.\n"
    "- **Q-learning is off-policy**: it learns the values of the greedy policy (its "
    "*target policy*) while its actions come from the ε-greedy one (its *behaviour "
    "policy*)."
)
with st.expander("The code: one episode of both learners, their two targets, ε-greedy"):
    show_source(TDControl.episode)
    show_source(Sarsa.target)
    show_source(QLearning.target)
    show_source(epsilon_greedy)

st.subheader("The cliff")
cliff = cliff_world()
st.markdown(
    "Sutton and Barto's cliff walking (example 6.6), on lesson "
    f"{number('dp')}'s gridworld: {len(cliff.rows)} rows of {len(cliff.rows[0])} cells, the "
    "start S in the bottom left corner, the goal G in the bottom right, and between them, "
    f"along the bottom edge, the cliff: {sum(k == 'pit' for k in cliff.kinds)} pits P. Every "
    f"step pays {minus(CLIFF.step_reward, 'g')}, the step into the goal too; a step into the "
    f"cliff pays {minus(CLIFF.pit_reward, 'g')}. Moves never slip, and the return is not "
    "discounted (γ = 1): the shortest path, along the edge of the cliff, is the best one. "
    "**This course's version**: a pit ends the episode, as in lesson "
    f"{number('dp')}; in the book a fall sends the agent back to the start and the episode "
    f"goes on. Either way a fall costs {-CLIFF.pit_reward:g}; here it does not cost the walk "
    f"back as well. An episode that has not ended after {ControlConfig().max_steps} steps is "
    "cut off (truncated: its last update still bootstraps)."
)
st.markdown(
    "Both learners play the same number of **runs** side by side, each from its own table "
    "of zeros; run k plays on seed + k, and the chart averages the runs. Change ε and α "
    "between episodes: they apply from the next one."
)
link_number("cliff_epsilon", "q.grid.epsilon", 0.0, 0.5, 0.1)
link_number("cliff_alpha", "q.grid.alpha", 0.05, 1.0, 0.5)
link_number("cliff_runs", "q.grid.runs", 1, 50, 10)
link_number("cliff_seed", "q.grid.seed", 0, 10_000, 0)
e_col, a_col, r_col, s_col = st.columns(4)
e_col.slider("Exploration ε", 0.0, 0.5, 0.1, 0.01, key="q.grid.epsilon",
             help=f"{CONTROL_HELP['epsilon']}. Applies from the next episode.")  # fmt: skip
a_col.slider("Step size α", 0.05, 1.0, 0.5, 0.05, key="q.grid.alpha",
             help=f"{CONTROL_HELP['alpha']}. Applies from the next episode.")  # fmt: skip
grid_runs = r_col.slider("Runs", 1, 50, 10, key="q.grid.runs",
                         help=f"{CONTROL_HELP['runs']}. Changing it starts new runs.")  # fmt: skip
grid_seed = s_col.number_input(
    "Seed", 0, 10_000, 0, key="q.grid.seed",
    help="Run k plays on seed + k. Changing it starts new runs.",
)  # fmt: skip


def new_grid_runs() -> None:
    """Fresh tables for both learners, with the runs and seed of the widgets."""
    config = ControlConfig(runs=int(st.session_state["q.grid.runs"]))
    seed = int(st.session_state["q.grid.seed"])
    st.session_state["q.grid.lab"] = side_by_side(cliff, config, seed)
    st.session_state["q.grid.for"] = (config.runs, seed)


def play_grid(episodes: int) -> None:
    """Both learners play ``episodes`` more episodes with the widgets' ε and α."""
    for learner in st.session_state["q.grid.lab"].values():
        learner.epsilon = st.session_state["q.grid.epsilon"]
        learner.alpha = st.session_state["q.grid.alpha"]
        st.session_state["q.grid.played"] = (episodes, learner.run(episodes))


if st.session_state.get("q.grid.for") != (grid_runs, grid_seed):
    if "q.grid.for" in st.session_state:
        st.info("New runs: the number of runs or the seed changed, so both tables start again.")
    new_grid_runs()
learners: dict[str, TDControl] = st.session_state["q.grid.lab"]
b1, b2, b3, b4 = st.columns(4)
full = any(learner.full for learner in learners.values())
b1.button(
    "Step one episode", key="q.grid.step", on_click=play_grid, args=(1,), type="primary",
    disabled=full, help="Each learner plays one episode in every run.",
)  # fmt: skip
b2.button("Run 10 episodes", key="q.grid.run10", on_click=play_grid, args=(10,), disabled=full)
b3.button("Run 100 episodes", key="q.grid.run100", on_click=play_grid, args=(100,),
          disabled=full)  # fmt: skip
b4.button("New runs", key="q.grid.reset", on_click=new_grid_runs,
          help="Same settings, both tables back to 0.")  # fmt: skip
asked, played = st.session_state.pop("q.grid.played", (0, 0))
if played < asked:
    st.warning(
        f"Played {played} of the {asked} episodes asked for: a learner keeps at most "
        f"{MAX_EPISODES:,} episodes, and one press plays at most {MAX_WORK:,} steps' worth "
        "(runs × episodes × the cap). Press New runs to start again."
    )


def episode_text(learner: TDControl) -> str:
    """What run 1's last episode did, and where its greedy path goes, from the numbers."""
    if not learner.episodes:
        return "No episode yet: press Step one episode."
    path, steps = learner.paths[0], int(learner.lengths[-1, 0])
    end = cliff.kinds[path[-1]]
    how = {"goal": "reached the goal", "pit": "fell into the cliff"}.get(
        end, f"was cut off at {steps} steps"
    )
    row = crossing_row(cliff, learner.greedy_actions(0))
    pit_row = len(cliff.rows) - 1
    greedy = (
        "reaches no goal yet (it goes round a loop or bumps into an edge)"
        if row is None
        else "runs right beside the cliff"
        if row == pit_row - 1
        else f"keeps {pit_row - row} rows above the cliff"
    )
    return (
        f"Run 1's episode {learner.episodes} (the line) {how} after {steps} steps, with a sum "
        f"of rewards of {minus(learner.returns[-1, 0], '.0f')}. Its greedy policy's path "
        f"from S {greedy}."
    )


for name, learner in learners.items():
    title = f"{name}, run 1: max over a of Q(s, a), the greedy arrows, the last episode"
    st.plotly_chart(viz.q_grid(cliff, learner.Q[0], learner.paths[0], title),
                    key=f"q.grid.{name}")  # fmt: skip
    st.caption(episode_text(learner))
st.plotly_chart(
    viz.cliff_returns_chart({name: lr.returns for name, lr in learners.items()}),
    key="q.grid.returns",
)
if all(learner.episodes for learner in learners.values()):
    last = min(50, min(learner.episodes for learner in learners.values()))
    said = "; ".join(
        f"{name} {minus(lr.returns[-last:].mean())} per episode, "
        f"{lr.fell[-last:].mean():.0%} of them in the cliff"
        for name, lr in learners.items()
    )
    st.caption(
        "Thin lines: each episode's sum of rewards, averaged over the runs; thick: that mean "
        f"averaged over the last {SMOOTH} episodes as well. "
        f"Over the last {last} episodes of all {grid_runs} runs: {said}. The figure of "
        "Sutton and Barto's example 6.6 draws the same comparison (there a fall costs the "
        "walk back too)."
    )

# ======================================================== then, on the pendulum
st.header("Then, on the pendulum")
st.markdown(
    f"The cliff has {cliff.n_states} states, each of them exactly known. The pendulum's "
    "states are "
    "continuous, so the table below is built on bins of them. What follows is Q-learning "
    "once more, from its goal to its update, there."
)

# ------------------------------------------------------------------ the goal: Q*
st.subheader("The goal: the optimal action values Q*")
st.markdown(
    "The **optimal action value** $Q^*(s, a)$ is the expected discounted return after taking "
    "action $a$ in state $s$ and acting optimally from then on. Knowing it is enough to act "
    "optimally: in every state take $\\arg\\max_a Q^*(s, a)$. $Q^*$ satisfies the **Bellman "
    "optimality equation**: one step's reward, then the best value of wherever that step lands."
)
st.latex(
    r"Q^*(s, a) = \mathbb{E}_{(r,\, s') \sim p(\cdot \mid s, a)}"
    r"\Big[\, r + \gamma\,(1 - d)\,\max_{a'} Q^*(s', a') \Big]"
)
st.markdown(
    "Here $r$ is the reward $r_{t+1}$ that follows $(s, a) = (s_t, a_t)$, and $s'$ the next "
    "state. $d = 1$ when $s'$ ends the episode by **termination** (a terminal state: nothing "
    "follows, so no future value), else $d = 0$. Pendulum never terminates: its episodes are "
    "**truncated** after 200 steps by a time limit that is not part of the task, so here $d$ "
    "is always 0 and the future always counts."
)

# --------------------------------------------------------------- the sample update
st.subheader("From the equation to an update")
st.markdown(
    "The expectation needs the environment's model $p$, which the agent does not have. "
    "Q-learning uses instead the one transition $(s, a, r, s', d)$ it just experienced, and "
    "moves its estimate part of the way toward what that sample says:"
)
st.latex(
    r"Q(s, a) \leftarrow Q(s, a) + \alpha\,\big[\underbrace{r + \gamma\,(1 - d)\max_{a'} "
    r"Q(s', a')}_{\text{target } y} - Q(s, a)\big]"
)
st.markdown(
    "The bracket is lesson 4's TD error, now for an action value: δ = y − Q(s, a), how "
    "much better or worse the step went than the table predicted. The target bootstraps "
    "from the table's own value of $s'$, as on the cliff above, so each update carries "
    "what the table knows one step back. α (the learning rate) sets how far each update "
    "moves toward the target. γ (the discount) sets how much the future counts: a return "
    "looks about 1/(1−γ) steps ahead, 50 steps for γ = 0.98."
)
with st.expander("When does this converge? (and why it does not quite, here)"):
    st.markdown(
        "On a finite MDP with γ < 1 and bounded rewards, tabular Q-learning converges to "
        "$Q^*$ with probability 1 (Watkins & Dayan, 1992; Sutton & Barto §6.5) if\n"
        "- every state–action pair is updated infinitely often (the behaviour keeps "
        "exploring), and\n"
        "- each pair's step sizes $\\alpha_n$ (at its $n$-th update) satisfy the "
        "**Robbins–Monro** conditions $\\sum_n \\alpha_n = \\infty$ (large enough to get "
        "anywhere) and $\\sum_n \\alpha_n^2 < \\infty$ (shrinking, so the noise of the samples "
        "averages out), as $\\alpha_n = 1/n$ does.\n\n"
        "This page breaks these, as most practical uses do:\n"
        "- α is **constant**, so $\\sum_n \\alpha_n^2 = \\infty$: the table does not settle "
        "but keeps moving around its target, the more so the larger α.\n"
        "- ε ends at ε end > 0, so exploration goes on, but cells the pendulum seldom reaches "
        "are updated seldom.\n"
        "- The binned pendulum is **not Markov**. One cell holds many pendulums (different θ "
        "and θ̇ within its bounds), and which cell comes next depends on where in the cell the "
        "pendulum is, which the agent cannot see. The same (cell, torque) leads to different "
        "next cells, with odds that depend on how the current policy brings pendulums into "
        "that cell. So the values of a cell change when the policy changes: there is no fixed "
        "MDP for the theorem to speak about, and a greedy policy that was good can get worse "
        "again. That is one reason the evaluation returns below rise and fall."
    )

# ------------------------------------------------------------- off-policy vs SARSA
st.subheader("Off-policy: learning about the greedy policy while exploring")
st.markdown(
    "The target takes $\\max_{a'}$: the value of the *best* next action, whatever the agent "
    "will really do next. So Q-learning learns the values of the greedy policy (the **target "
    "policy**) while the data comes from an exploring one (the **behaviour policy**): it is "
    "off-policy, as the cliff showed above. SARSA, met there beside it, is its on-policy "
    "twin: its target uses the action $a'$ the agent actually takes next, so it learns the "
    "values of the exploring policy itself, exploration included."
)
left, right = st.columns(2)
left.latex(r"\text{Q-learning: } y = r + \gamma\,(1 - d)\max_{a'} Q(s', a')")
right.latex(r"\text{SARSA: } y = r + \gamma\,(1 - d)\,Q(s', a'_{\text{taken}})")
st.markdown(
    "Why this matters later: Q-learning's target needs only $(s, a, r, s', d)$, and given "
    "$(s, a)$ the environment alone produces $r$, $s'$ and $d$. A transition collected by "
    "*any* policy, an old one or a random one, is still a valid sample of the Bellman "
    "optimality equation. That is what allows DQN (next lesson) to learn from a **replay "
    "buffer** of old transitions."
)
st.markdown(
    "Here the behaviour is **ε-greedy**: with probability ε a random action, otherwise the "
    "best one in the table; ε shrinks linearly from ε start to ε end over the first ε decay "
    "steps. The table starts at 0, at or above every true value (no reward is positive), so "
    "actions not yet tried look best: that optimism explores too."
)

# ------------------------------------------------------------------------- knobs
with st.sidebar:
    st.header("Q-learning settings")
    base = get_algo("qlearning").config()
    changes = knob_widgets(base, KNOBS, "q")
    link_choice("angle_bins", "q.angle_bins", BIN_OPTIONS, base.obs_bins[0])
    angle_bins = st.select_slider(
        "state bins: angle θ", BIN_OPTIONS, value=base.obs_bins[0], key="q.angle_bins",
        help="How many cells the angle [-π, π) is cut into. Changing it starts a new run.",
    )  # fmt: skip
    link_choice("velocity_bins", "q.velocity_bins", BIN_OPTIONS, base.obs_bins[1])
    velocity_bins = st.select_slider(
        "state bins: angular velocity θ̇", BIN_OPTIONS, value=base.obs_bins[1],
        key="q.velocity_bins",
        help="How many cells the angular velocity [-8, 8] is cut into. Changing it starts a "
        "new run.",
    )  # fmt: skip
    seed = seed_input("q")
    settings_link()
config = make_config("qlearning", obs_bins=(angle_bins, velocity_bins), **changes)
shown = config if config is not None else base
n_actions = shown.n_action_bins
n_states = angle_bins * velocity_bins

# ---------------------------------------------------------------- the table itself
st.subheader("The pendulum as a table")
torque_list = ", ".join(f"{u:g}" for u in np.linspace(-2.0, 2.0, n_actions))
st.markdown(
    "A table needs finitely many states and actions, so the pendulum is cut into a grid: "
    f"the angle θ ∈ [−π, π) into {angle_bins} bins, the angular velocity θ̇ ∈ [−8, 8] into "
    f"{velocity_bins}, and the torque $u \\in [-2, 2]$ into {n_actions} evenly spaced values "
    f"({torque_list}). The table has {angle_bins} × {velocity_bins} = {n_states:,} states "
    f"× {n_actions} actions = **{n_states * n_actions:,} entries**. The agent only ever "
    "knows which **cell** it is in."
)


# ------------------------------------------------------------- one update, numbers
@st.cache_data(max_entries=16, show_spinner=False)
def worked_update(cfg: QLearningConfig, run_seed: int) -> tuple[str, int]:
    """The STEP_SIZE-th update of a fresh run with these settings, as the update's LaTeX,
    and how many table entries still hold their starting value."""
    trainer = Trainer("qlearning", cfg, ENV_ID, run_seed, eval_every=10**9, eval_episodes=1)
    trainer.run(steps=STEP_SIZE)
    return update_latex(trainer), int(np.sum(trainer.agent.q == cfg.init_q))


def update_latex(trainer: Trainer | TrainerView) -> str:
    update, grid = trainer.agent.last_update, state_grid(trainer.env)
    torque = float(action_values(trainer.env)[int(update["a"])][0])
    cfg = trainer.agent.config
    return viz.q_update_latex(
        update, cfg.alpha, cfg.gamma, grid.decode(update["s"]), grid.decode(update["s_next"]),
        torque,
    )  # fmt: skip


st.subheader("One update, with its numbers")
st.markdown(
    f"Here is the {STEP_SIZE:,}th update of a fresh run with the settings in the sidebar "
    f"(seed {seed}), which is what one press of **Step** below gives. Read it from the top: "
    "the cell $s$ and torque $a$, the reward $r$ that step earned and the cell $s'$ it "
    "landed in; then the update with those numbers put in. States are shown as the centre of "
    "their cell (θ, θ̇): the agent cannot tell two pendulums in the same cell apart."
)
if config is not None:
    latex, untouched = worked_update(config, seed)
    st.latex(latex)
    st.caption(
        f"After {STEP_SIZE:,} steps, {untouched:,} of the table's {n_states * n_actions:,} "
        f"entries still hold their starting value {config.init_q:g}. Where all of $s'$'s "
        "entries still do, the future term is γ × 0 and the target is just the reward; as "
        "the table fills in, the future term grows."
    )
equation_beside_code(
    r"\begin{aligned} y &= r + \gamma\,(1 - d)\max_{a'} Q(s', a') \\"
    r" Q(s, a) &\leftarrow Q(s, a) + \alpha\,\big[y - Q(s, a)\big] \end{aligned}",
    (QLearningAgent.td_target, QLearningAgent.update),
    "The same update in the code: d is `terminated` (never 1 on Pendulum). One table entry "
    "changes per step.",
)  # fmt: skip


# ---------------------------------------------------------------------- the run
build = recipe("qlearning", ENV_ID, seed, eval_every=5_000, eval_episodes=5)


def render(trainer: TrainerView) -> None:
    agent, grid, torques = trainer.agent, state_grid(trainer.env), action_values(trainer.env)
    update = agent.last_update
    maps = probe.q_table_maps(
        agent.q, grid.grid_shape, grid.bin_centers, torques, agent.config.init_q
    )
    table_metrics(agent, maps)
    marker = tuple(grid.decode(update["s"])) if update else None
    values, torque = viz.value_map_figures(maps, marker, "last updated state")
    left, right = st.columns(2)
    left.plotly_chart(values, key="q.values")
    right.plotly_chart(torque, key="q.policy")
    st.caption(
        "Each cell is one row of the table; grey cells were never visited, so the table knows "
        "nothing there. No reward is positive and the table starts at 0, so rarely visited "
        "cells look good at first: that optimism pulls the agent toward them. As they are "
        "visited the values settle, and the best states become those near upright (θ = 0) and "
        "slow. × marks the state of the last update."
    )
    last_update(trainer)
    left, right = st.columns(2)
    left.plotly_chart(viz.returns_chart(trainer.history, solve_threshold(ENV_ID)), key="q.returns")
    left.caption(
        "Grey: training episodes (with ε-exploration). Red: the greedy policy, mean over 5 fixed "
        "starts, every 5,000 steps. The dashed line is this course's mark for solved: a mean "
        "greedy return of −200 or better at an evaluation (Pendulum-v1 has no official one)."
    )
    right.plotly_chart(
        viz.metric_chart(trainer.history, {"epsilon": "ε"}, "Exploration rate ε", "ε"),
        key="q.epsilon",
    )


def table_metrics(agent: QLearningAgent, maps: probe.ValueMaps) -> None:
    rows, columns = agent.q.shape
    cols = st.columns(3)
    cols[0].metric("Table entries", f"{rows * columns:,}", help="states × actions")
    cols[1].metric("States visited", f"{maps.visited:.0%}", help="rows updated at least once")
    cols[2].metric("ε now", f"{agent.epsilon:.2f}", help="chance of a random action")


def last_update(trainer: TrainerView) -> None:
    st.markdown("**The last update, with its numbers**")
    if not trainer.agent.last_update:
        st.caption("Press Step or Train: the latest update appears here.")
        return
    st.latex(update_latex(trainer))


st.subheader("Train it")
st.markdown(
    "α, γ and ε apply while training runs. The bins change the table's shape, so changing "
    "them starts a fresh run.\n\n"
    "Tabular Q-learning is cheap per step but needs very many steps, and what it learns "
    f"keeps moving. {pendulum_sentence(results.load('qlearning_pendulum'))} The first "
    "evaluation at the line or better counts as solved, even if a later one falls back."
)
if config is not None:
    live_trainer("q", build, config, render, settings={"seed": seed}, step_size=STEP_SIZE)

# ----------------------------------------------------------- why it does not scale
st.subheader("Why a table does not scale")
st.plotly_chart(viz.table_growth_chart(angle_bins, n_actions, GROWTH_MARKS), key="q.growth")
st.markdown(
    f"This pendulum's table has {n_states:,} states ({angle_bins} × {velocity_bins} cells) "
    f"and {n_states * n_actions:,} entries. With $B$ bins on each of $d$ state dimensions "
    "and $n$ actions a table has $B^d \\cdot n$ entries; the chart keeps "
    f"$B$ = {angle_bins} (the angle's bins) and $n$ = {n_actions}. A cart-pole has four "
    "state dimensions, a MuJoCo robot tens: the table grows **exponentially** with the "
    "dimension (the *curse of dimensionality*). Worse than the memory, every cell must be "
    "visited many times before its value is right, and nothing learnt in one cell helps its "
    "neighbours. Actions need bins too: a robot arm with 6 motors at 5 torques each already "
    "has 5⁶ = 15,625 actions per state.\n\n"
    "**Why this lesson has no cart-pole.** Lesson 9's cart-pole balance has four state "
    "dimensions: binned 3 × 6 × 8 × 12 over the cart's position and speed and the pole's "
    "angle and speed, with 3 forces (−10, 0 and +10 N), its table has 5,184 entries. "
    f"{cart_sentence(results.load('qlearning_cart'))} Its three position cells are 1.6 m "
    "wide, too coarse to see the cart drifting towards an end, and finer cells multiply the "
    "states that must each be visited many times. Lesson 9's DDPG balances the same cart "
    "with a network instead (its page says how fast, from its own runs).\n\n"
    "The way out is **function approximation**: a neural network $Q(s, a\\,|\\,\\theta)$ with "
    "far fewer parameters than cells, which generalises from the states it has seen to "
    "similar ones. That is **DQN**, the next lesson."
)

experiments_section("q")
