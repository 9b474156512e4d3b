"""Lesson 6: a linear value function on features first (the 1000-state walk, Baird's
counterexample in the deadly triad), then DQN on binned torques, its replay buffer and target
network switchable."""

import numpy as np
import streamlit as st

from ddpg_core import viz
from ddpg_core.agents import DQNAgent, get_algo
from ddpg_core.config import field_help, structural_changes
from ddpg_core.course import number
from ddpg_core.envs import action_values
from ddpg_core.evaluation import solve_threshold
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer
from ddpg_core.labs import probe
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.tabular.linear import (
    BAIRD_BOUND,
    BAIRD_VARIANTS,
    FEATURES,
    GROUP_OPTIONS,
    MAX_EPISODES,
    TILE_WIDTH,
    TILING_OPTIONS,
    WALK,
    LinearConfig,
    LinearLab,
    baird_run,
    best_weights,
    expected_update,
    gradient_mc_episode,
    off_policy_td0_step,
    reach_of_one_update,
    rms_error,
    semi_gradient_td0_episode,
    td_fixed_point,
)
from ddpg_core.trainer import Trainer, recipe
from ddpg_core.ui import (
    Drawing,
    Knob,
    chart_grid,
    equation_beside_code,
    knob_widget,
    knob_widgets,
    live_trainer,
    make_config,
    seed_input,
    show_source,
)
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.experiment import experiments_section
from ddpg_core.ui.instruments import (
    LOOK_INSIDE_S,
    agent_at,
    greedy_replay,
    one_update,
    replay_contents,
)
from ddpg_core.ui.links import link_choice, link_number, settings_link
from ddpg_core.viz import linear as lviz

require_app_navigation()

ENV_ID = "Pendulum-v1"
KNOBS = (
    Knob("gamma", options=(0.8, 0.9, 0.95, 0.98, 0.99, 0.995)),
    Knob("lr", options=(1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2)),
    Knob("epsilon_start", 0.0, 1.0, 0.05),
    Knob("epsilon_end", 0.0, 1.0, 0.01),
    Knob("epsilon_decay_steps", options=(1_000, 5_000, 10_000, 30_000, 100_000)),
    Knob("n_action_bins", options=(2, 3, 5, 9, 15, 21)),
)
COPY_EVERY = Knob("target_update_every", options=(1, 10, 100, 500, 1_000, 5_000))
FA_HELP = field_help(LinearConfig)
FA_ALPHAS = (0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
BAIRD_STEPS = (1_000, 2_000, 5_000, 10_000, 20_000)
BAIRD_ALPHAS = (0.001, 0.005, 0.01, 0.02)
HUBER = (
    r"\ell(\delta) = \begin{cases} \tfrac12\,\delta^2 & |\delta| \le 1 \\"
    r" |\delta| - \tfrac12 & |\delta| > 1 \end{cases}"
)


def jumpier(lab: LinearLab) -> str:
    """Which method's error changed more from one episode to the next, lately (measured)."""
    if lab.episodes < 20:
        return ""
    jumps = {m: float(np.abs(np.diff(lab.errors[m][-100:])).mean()) for m in ("mc", "td0")}
    more, less = sorted(jumps, key=jumps.get, reverse=True)
    names = {"mc": "gradient Monte Carlo's", "td0": "semi-gradient TD(0)'s"}
    said = (
        f" Over the last {min(lab.episodes, 100)} episodes {names[more]} error changed by "
        f"{jumps[more]:.4f} per episode on average, {names[less]} by {jumps[less]:.4f}."
    )
    why = (
        " A Monte Carlo target is a whole episode's return, +1 or −1, and moves every feature "
        f"the episode visited (lesson {number('td')}'s variance)."
    )
    return said + (why if more == "mc" else "")


def baird_runs(steps: int, alpha: float, seed: int) -> dict:
    """Every variant of Baird's counterexample for these settings, once per session."""
    memo = st.session_state.setdefault("dqn.baird.memo", {})
    if (steps, alpha, seed) not in memo:
        memo.clear()  # one set of settings kept: a few MB at 20,000 steps
        memo[steps, alpha, seed] = {
            v: baird_run(v, steps, alpha, runs=1, seed=seed) for v in BAIRD_VARIANTS
        }
    return memo[steps, alpha, seed]


def baird_rows(runs: dict) -> list[dict]:
    """One row per variant: what it measured, and the expected update's eigenvalue."""
    rows = []
    for variant, run in runs.items():
        at = run.diverged_at[0]
        eig = round(float(np.linalg.eigvals(expected_update(variant)).real.min()), 4) + 0.0
        rows.append({
            "run": BAIRD_VARIANTS[variant],
            "largest ‖w‖": f"{run.norms[:, 0].max():,.1f}",
            "diverged": f"at step {at:,}" if at is not None else "no",
            "smallest real part of A's eigenvalues": f"{eig:.4f}".replace("-", "−"),
        })  # fmt: skip
    return rows


st.title(f"{number('dqn')} · DQN: a neural network instead of a table")

# --------------------------------------------------------- before the network: linear
st.subheader("Before the network: a linear function of features")
st.markdown(
    f"Lesson {number('td')} kept one number per state in a table, and an update of one "
    "state taught nothing about any other. With a thousand states, or the pendulum's "
    "continuum of them, that is hopeless. **Function approximation** replaces the table "
    "by a function $\\hat v(s, \\mathbf w)$ with a weight vector $\\mathbf w$ much shorter "
    "than the list of states (Sutton & Barto, chapter 9). The simplest is **linear** in a "
    "**feature vector** $\\mathbf x(s)$, a few numbers computed from the state:"
)
st.latex(r"\hat v(s, \mathbf w) = \mathbf w^\top \mathbf x(s) = \sum_i w_i\, x_i(s)")
st.markdown(
    f"The task is Sutton & Barto's **1000-state random walk** (their Example 9.1): states "
    f"1 to {WALK.n_states:,} in a row, every episode starts at state {WALK.start}, and "
    f"each step jumps to one of the {WALK.jump} states on its left or one of the "
    f"{WALK.jump} on its right, all with equal chance. A jump past an end ends the "
    "episode there with reward −1 on the left, +1 on the right; every other step pays 0 "
    f"and γ = 1. As in lesson {number('td')}, the true values solve $(I - P)\\,v = \\bar r$, "
    f"here {WALK.n_states:,} equations, which NumPy solves; the learners never see them."
)
st.markdown(
    "Two kinds of features, both 0 or 1. **State aggregation**: the states are cut into "
    "groups of adjacent states, and feature i is 1 in group i only, so $\\hat v$ is a "
    "staircase with one weight per step. **Tile coding**: several *tilings*, each cutting "
    f"the row into tiles {TILE_WIDTH} states wide, each tiling shifted a little from the "
    "last; $\\mathbf x(s)$ has one 1 per tiling, so $\\hat v(s)$ adds up the weights of "
    "the tiles that contain s."
)
f_col, g_col, a_col, s_col = st.columns(4)
link_choice("features", "dqn.fa.features", list(FEATURES), default="aggregation")
features = f_col.radio("Features", list(FEATURES), format_func=FEATURES.get,
                       key="dqn.fa.features", help=FA_HELP["features"])  # fmt: skip
if features == "aggregation":
    link_choice("groups", "dqn.fa.groups", list(GROUP_OPTIONS), default=10)
    size = g_col.select_slider("Groups", list(GROUP_OPTIONS), value=10, key="dqn.fa.groups",
                               help=FA_HELP["groups"])  # fmt: skip
    fa_sizes = {"groups": size}
else:
    link_choice("tilings", "dqn.fa.tilings", list(TILING_OPTIONS), default=5)
    size = g_col.select_slider("Tilings", list(TILING_OPTIONS), value=5, key="dqn.fa.tilings",
                               help=FA_HELP["tilings"])  # fmt: skip
    fa_sizes = {"tilings": size}
link_choice("fa_alpha", "dqn.fa.alpha", list(FA_ALPHAS), default=0.005)
fa_alpha = a_col.select_slider("Step size α", list(FA_ALPHAS), value=0.005,
                               key="dqn.fa.alpha", help=FA_HELP["alpha"])  # fmt: skip
link_number("fa_seed", "dqn.fa.seed", 0, 10_000, 0)
fa_seed = s_col.number_input("Seed", 0, 10_000, 0, key="dqn.fa.seed", help=FA_HELP["seed"])
fa_config = LinearConfig(features, alpha=fa_alpha, seed=int(fa_seed), **fa_sizes)
X = fa_config.matrix()
st.plotly_chart(
    lviz.features_chart(X, f"The features: {X.shape[1]} of them, "
                        f"{int(X[WALK.start].sum())} on in every state"),
    key="dqn.fa.features_chart",
)  # fmt: skip

st.markdown(
    "**Generalisation.** The gradient of a linear $\\hat v$ with respect to the weights is "
    "the feature vector itself, $\\nabla \\hat v(s, \\mathbf w) = \\mathbf x(s)$. So an "
    "update of one state's value towards a target U,"
)
st.latex(
    r"\mathbf w \leftarrow \mathbf w + \alpha\,\big[\,U - \hat v(S, \mathbf w)\,\big]\,"
    r"\nabla \hat v(S, \mathbf w), \qquad \nabla \hat v(S, \mathbf w) = \mathbf x(S)"
)
st.markdown(
    "changes only the weights of the features that are on in S, and with them the value "
    "of **every state that shares one**. Below: one update from $\\mathbf w = 0$ at the "
    "state you pick, towards U = 1, with $\\alpha = 1/\\mathbf x(S)^\\top \\mathbf x(S)$, "
    "the step that puts $\\hat v(S)$ exactly on its target."
)
link_number("probe_state", "dqn.fa.state", 1, WALK.n_states, 300)
probe_state = st.slider("State updated", 1, WALK.n_states, 300, key="dqn.fa.state")
before, after = reach_of_one_update(X, probe_state, 1.0)
moved = int(np.count_nonzero(after != before))
st.plotly_chart(lviz.generalisation_chart(before, after, probe_state), key="dqn.fa.reach")
st.caption(
    f"That one update changed the value of {moved:,} of the {WALK.n_states:,} states: the "
    "states that share a feature with the state updated. A table would have changed one."
)

st.markdown(
    "**Two ways to learn w.** **Gradient Monte Carlo** (Sutton & Barto, equation 9.7) uses "
    "the return $G_t$ as the target, after the episode. $G_t$ does not depend on w, so this "
    "is true stochastic gradient descent on the squared error $[G_t - \\hat v(S_t, "
    "\\mathbf w)]^2$. **Semi-gradient TD(0)** uses lesson "
    f"{number('td')}'s TD target, after each step. That target contains "
    "$\\hat v(S_{t+1}, \\mathbf w)$, and so depends on w too, but the update follows "
    "the gradient of $\\hat v(S_t, \\mathbf w)$ only, as if the target were a fixed "
    'number: a **semi-gradient** (§9.3). DQN does the same below ("The target is held '
    'fixed").'
)
st.latex(
    r"\begin{aligned}\text{gradient MC:}\quad \mathbf w &\leftarrow \mathbf w + \alpha\,"
    r"\big[\,G_t - \hat v(S_t, \mathbf w)\,\big]\,\mathbf x(S_t) \\ \text{semi-gradient TD(0):}"
    r"\quad \mathbf w &\leftarrow \mathbf w + \alpha\,\big[\,R_{t+1} + \gamma\,\hat v(S_{t+1},"
    r" \mathbf w) - \hat v(S_t, \mathbf w)\,\big]\,\mathbf x(S_t)\end{aligned}"
)
with st.expander("The code behind these equations"):
    show_source(gradient_mc_episode)
    show_source(semi_gradient_td0_episode)
st.markdown(
    "The error weighs each state by how often it is met: Sutton & Barto's **VE** "
    "(equation 9.1) with μ(s) the **on-policy distribution**, the fraction of time the walk "
    "spends in s (solved from equation 9.2, $\\eta = h + P^\\top \\eta$ with h the start). "
    "The charts show its root:"
)
st.latex(
    r"\sqrt{\overline{VE}(\mathbf w)} = \sqrt{\textstyle\sum_s \mu(s)\,"
    r"\big[v(s) - \hat v(s, \mathbf w)\big]^2}"
)

lab: LinearLab | None = st.session_state.get("dqn.fa.lab")
if lab is None or structural_changes(lab.config, fa_config):
    if lab is not None:
        st.info("A new run: the features or the seed changed; both learners start again at w = 0.")
    lab = st.session_state["dqn.fa.lab"] = LinearLab(fa_config)
lab.config = fa_config  # α applies from the next episode
fa_left = MAX_EPISODES - lab.episodes
b1, b2, b3, b4 = st.columns(4)
b1.button("Step one episode", key="dqn.fa.step", on_click=lab.run, args=(1,),
          disabled=fa_left < 1, type="primary")  # fmt: skip
b2.button("Run 100 episodes", key="dqn.fa.run100", on_click=lab.run, args=(100,),
          disabled=fa_left < 100)  # fmt: skip
b3.button("Run 1,000 episodes", key="dqn.fa.run1000", on_click=lab.run, args=(1_000,),
          disabled=fa_left < 1_000)  # fmt: skip
b4.button("Reset", key="dqn.fa.reset", on_click=lambda: st.session_state.pop("dqn.fa.lab"),
          help="w back to 0; the same seed walks the same episodes again.")  # fmt: skip
if fa_left < 1_000:
    st.caption(f"This run has {lab.episodes:,} episodes; one run keeps {MAX_EPISODES:,}.")
w_best, w_td = best_weights(lab.X, lab.truth, lab.mu), td_fixed_point(lab.X)
best = lab.X[1:-1] @ w_best
lowest = float(rms_error(w_best[None], lab.X, lab.truth, lab.mu)[0])
td_point = float(rms_error(w_td[None], lab.X, lab.truth, lab.mu)[0])
m1, m2, m3 = st.columns(3)
m1.metric("Episodes walked", f"{lab.episodes:,}")
m2.metric("RMS error, gradient MC", f"{lab.errors['mc'][-1]:.3f}")
m3.metric("RMS error, semi-gradient TD(0)", f"{lab.errors['td0'][-1]:.3f}")
v_col, e_col = st.columns(2)
estimates = {m: lab.values(m) for m in ("mc", "td0")}
v_col.plotly_chart(
    lviz.values_chart(estimates, lab.truth, f"v̂(s, w) after {lab.episodes:,} episodes", best,
                      lab.X[1:-1] @ w_td),
    key="dqn.fa.values",
)  # fmt: skip
e_col.plotly_chart(lviz.rms_chart(lab.errors), key="dqn.fa.rms")
st.markdown(
    f"Both learners walk the same episodes with α = {lab.config.alpha:g}. The dotted line "
    f"is the best these features can do, the w of the lowest VE (weighted least squares "
    f"on the true values): RMS error {lowest:.3f}. Gradient Monte Carlo's target is "
    "unbiased, so on average its w moves towards that line; how close it stays depends on "
    "α, since each return is +1 or −1 and a large α follows the last few episodes' returns. "
    "Semi-gradient TD(0) is pulled instead towards the **TD fixed point** (dash-dot), the w "
    "at which its expected "
    f"update is 0 (equation 9.12), whose RMS error here is {td_point:.3f}: it bootstraps "
    "from its own approximate values, and their error stays in its targets "
    "(Sutton & Barto's figures 9.1 and 9.2)." + jumpier(lab)
)
st.caption(
    f"With k features on in every state (here k = {int(lab.X[WALK.start].sum())}), one "
    "update moves $\\hat v(S_t)$ by α·k times its error, since $\\mathbf x^\\top \\mathbf x "
    "= k$: tile coding with 5 tilings takes 5 times longer steps than aggregation at the "
    "same α (Sutton & Barto suggest α = 1/(τ·k) to learn in about τ visits, their equation "
    "9.19)."
)

st.subheader("The network: DQN")

st.markdown(
    "A Deep Q-Network (Mnih et al., 2015) keeps Q-learning's target and replaces the table "
    "by a neural network $Q(s, \\cdot\\,|\\,\\theta)$ with weights θ: it reads the raw "
    "observation (the cosine and sine of the pendulum's angle and its angular velocity, no "
    "bins) and outputs one Q value per action. It is trained by gradient descent to shrink "
    "the TD error on transitions $(s, a, r, s', d)$ drawn from a replay buffer $D$:"
)
st.latex(
    r"L(\theta) = \mathbb{E}_{(s,a,r,s',d) \sim D}\Big[\,\ell\big(\underbrace{r + \gamma\,"
    r"(1 - d)\max_{a'} Q(s', a'\,|\,\theta^-)}_{y} - Q(s, a\,|\,\theta)\big)\Big]"
)
st.latex(HUBER)
st.markdown(
    "ℓ is the **Huber loss**: the square for small errors, linear for large ones, so one "
    "surprising transition cannot give a huge gradient. The DQN paper clips the error term "
    "to [−1, 1], which gives the same gradient. θ⁻ are the weights of a *target network*, "
    "explained below. On this page θ in the equations names the network's weights; the "
    "maps below keep θ on their axes for the pendulum's angle.\n\n"
    "Because similar states give similar outputs, what the network learns in one state "
    "carries over to its neighbours: no cell has to be visited to get a value. Actions are "
    "still a finite list, because of the $\\max_{a'}$: here the torque is cut into a few values."
)

# ------------------------------------------------------------------ semi-gradient
st.subheader("The target is held fixed")
st.markdown(
    "y depends on the network too, but DQN does not differentiate through it: y is treated "
    "as a fixed number and only $Q(s, a\\,|\\,\\theta)$ is pulled toward it. This is a "
    "**semi-gradient** (Sutton & Barto §9.3), as in the linear TD(0) of the first section: "
    "it ignores how a change of θ would also move "
    "the target. In the code it is `@torch.no_grad()` on `DQNAgent.td_target` below: no "
    "gradient flows through y, even when the target network is off and y comes from θ itself."
)
with st.expander("The semi-gradient, written out"):
    st.latex(
        r"\nabla_\theta L = -\,\mathbb{E}\big[\,\ell'(\delta)\,\nabla_\theta Q(s, a\,|\,"
        r"\theta)\big], \qquad \delta = y - Q(s, a\,|\,\theta), \quad y \text{ held fixed}"
    )
    st.markdown(
        "The full gradient of $L$ would add a term $\\ell'(\\delta)\\,\\nabla_\\theta y$ "
        "(the *residual gradient*, Baird 1995), which also moves the next state's value to "
        "meet the prediction. Sutton & Barto (§11.5) show that this is slow and can "
        "converge to the wrong values; semi-gradient TD is what is used in practice, DQN "
        "and DDPG included. The price: it is not the gradient of any objective, so the "
        "guarantees of gradient descent do not apply, and with off-policy data and a "
        "network it can diverge (the deadly triad below)."
    )
with st.expander("The optimiser that takes the step: Adam"):
    st.markdown(
        "Plain gradient descent moves each weight by $\\alpha\\, g$, the learning rate "
        "times its gradient, so a loss ten times larger takes steps ten times longer. "
        "In RL the loss's scale drifts: the targets start near the rewards and grow with "
        "the values the network learns, so this course's agents use **Adam** "
        "(Kingma & Ba, 2015; the DDPG paper did too, the DQN paper used RMSProp, a close "
        "relative). For each weight, with gradient $g_t$ at its $t$-th step, Adam keeps "
        "running averages of the gradient and of its square, corrects them for starting at "
        "0, and steps by their ratio:"
    )
    st.latex(
        r"m_t = \beta_1 m_{t-1} + (1 - \beta_1)\, g_t, \qquad "
        r"v_t = \beta_2 v_{t-1} + (1 - \beta_2)\, g_t^2, \qquad "
        r"\theta \leftarrow \theta - \alpha\, \frac{m_t / (1 - \beta_1^t)}"
        r"{\sqrt{v_t / (1 - \beta_2^t)} + \epsilon}"
    )
    st.markdown(
        "with PyTorch's defaults, which this code keeps: $\\beta_1 = 0.9$, "
        "$\\beta_2 = 0.999$, $\\epsilon = 10^{-8}$. The ratio is about ±1 while a weight's "
        "gradient keeps its sign and size, and smaller when it flips from step to step, so a "
        "weight "
        "moves by about α per step or less, whatever the loss's scale (Kingma & Ba bound "
        "the rare worst case by a few α): the learning rate is a step size in the "
        "weights' own units. What gets rescaled is "
        "every weight on its own, so Adam's step is not the gradient's direction: it is "
        "no longer plain descent on $L$. `descend` in `ddpg_core/nets.py` is where every "
        "network of this course takes its step: clear the gradients, backpropagate, "
        "`optimizer.step()`."
    )

# ------------------------------------------------------------------ the stabilisers
st.subheader("Two stabilisers: replay and a target network")
replay_col, target_col = st.columns(2)
replay_col.markdown(
    "**Replay buffer $D$.** Consecutive steps of one episode are almost the same state; "
    "learning from them in order is like studying one page over and over. Storing "
    "transitions and learning from random minibatches makes the samples closer to "
    "independent, as gradient descent assumes, and reuses each one many times.\n\n"
    "Replay needs an **off-policy** learner: the stored transitions were collected by older "
    "versions of the policy (older θ, larger ε). Q-learning's target takes $\\max_{a'}$, so "
    "it does not depend on which policy chose the actions (lesson 5). An on-policy method "
    "such as SARSA would learn about those old policies instead of the current one."
)
target_col.markdown(
    "**Target network θ⁻.** y is computed with the network's own estimates, so every update "
    "moves the target too: the network chases its own tail, which can make it oscillate or "
    "blow up. DQN computes y with a frozen copy θ⁻ and **copies** θ⁻ ← θ every C steps, "
    "so the regression has a fixed goal between copies. This fights **instability**; it "
    "does not remove **overestimation** (below). (DDPG, lesson 9, instead moves its targets "
    "a little every step.)"
)

st.subheader("The deadly triad")
st.markdown(
    "Sutton & Barto (§11.3) name three ingredients that together can make value learning "
    "diverge: **function approximation** (one update changes the values of many states), "
    "**bootstrapping** (targets built from the current estimates) and **off-policy** "
    "training (learning about the greedy policy from other policies' data). Any two without "
    "the third can be made safe; with all three there are examples where the values grow "
    "without bound (Baird, 1995). DQN has all three. Replay and the target network remove "
    "none of them: they make divergence much rarer in practice. Switch them off in the "
    "sidebar, or run the experiments at the end, to see how much they do here."
)
st.markdown(
    "**Baird's counterexample** (Sutton & Barto, Example 11.1) shows the triad at its "
    "smallest, with the linear TD(0) of this page's first section. Seven states, eight "
    "weights: $\\hat v(i) = 2w_i + w_8$ for the six upper states i = 1 … 6 and "
    "$\\hat v(7) = w_7 + 2w_8$. Every reward is 0 and γ = 0.99, so every true value is 0, "
    "and $\\mathbf w = 0$ would be exact. The *dashed* action goes to one of the six upper "
    "states at random, the *solid* one to state 7. The behaviour policy b takes dashed "
    "6 times in 7, so its next state is any of the seven with equal chance; the target "
    "policy π always takes solid. Off-policy semi-gradient TD(0) (equation 11.2) weighs each "
    "update by the **importance ratio** $\\rho_t = \\pi(A_t \\mid S_t) / b(A_t \\mid S_t)$: "
    "7 after solid, 0 after dashed. The weights start at (1, 1, 1, 1, 1, 1, 10, 1)."
)
st.latex(
    r"\mathbf w \leftarrow \mathbf w + \alpha\,\rho_t\,\big[\,R_{t+1} + \gamma\,"
    r"\hat v(S_{t+1}, \mathbf w) - \hat v(S_t, \mathbf w)\,\big]\,\mathbf x(S_t)"
)
st.markdown(
    "Beside it, the same run with one leg removed: **on-policy** (the states as π visits "
    "them: after its first step it stays in state 7, and ρ = 1), **no bootstrapping** "
    "(the target $R_{t+1} + \\gamma\\, v_\\pi(S_{t+1})$ uses the true values, solved from "
    "π's Bellman equation, instead of $\\hat v$), or **a table** (one weight per state, "
    "starting from the same values)."
)
st_col, al_col, sd_col = st.columns(3)
link_choice("baird_steps", "dqn.baird.steps", list(BAIRD_STEPS), default=5_000)
baird_steps = st_col.select_slider("Steps", list(BAIRD_STEPS), value=5_000,
                                   key="dqn.baird.steps")  # fmt: skip
link_choice("baird_alpha", "dqn.baird.alpha", list(BAIRD_ALPHAS), default=0.01)
baird_alpha = al_col.select_slider("Step size α", list(BAIRD_ALPHAS), value=0.01,
                                   key="dqn.baird.alpha")  # fmt: skip
link_number("baird_seed", "dqn.baird.seed", 0, 10_000, 0)
baird_seed = sd_col.number_input("Seed", 0, 10_000, 0, key="dqn.baird.seed")
baird = baird_runs(baird_steps, baird_alpha, int(baird_seed))
n_col, w_col = st.columns(2)
n_col.plotly_chart(lviz.baird_norms_chart(baird), key="dqn.baird.norms")
link_choice("baird_view", "dqn.baird.view", list(BAIRD_VARIANTS), default="triad")
with w_col:
    shown = st.selectbox("Weights of", list(BAIRD_VARIANTS), format_func=BAIRD_VARIANTS.get,
                         key="dqn.baird.view")  # fmt: skip
    st.plotly_chart(lviz.baird_weights_chart(baird[shown]), key="dqn.baird.weights")
st.dataframe(baird_rows(baird), hide_index=True, key="dqn.baird.table")
triad = baird["triad"]
if triad.diverged_at[0] is not None:
    said = (f"With all three legs, ‖w‖ passed {BAIRD_BOUND:,.0f} at step "
            f"{triad.diverged_at[0]:,}, where the run stopped, before any number "
            "overflows.")  # fmt: skip
else:
    said = (f"With all three legs, ‖w‖ went from {triad.norms[0, 0]:.1f} to "
            f"{triad.norms[-1, 0]:,.1f} in {baird_steps:,} steps without passing "
            f"{BAIRD_BOUND:,.0f}.")  # fmt: skip
others = max(float(baird[v].norms[:, 0].max()) for v in BAIRD_VARIANTS if v != "triad")
st.markdown(
    f"{said} With a leg removed, the largest ‖w‖ of the three runs was {others:,.1f}. "
    "The last column is the reason, computed from the model: the expected update is "
    "$\\mathbf w \\leftarrow \\mathbf w - \\alpha A \\mathbf w$, and when some eigenvalue "
    "of A has a negative real part, w grows along it from almost every start for every "
    "small α. None is negative with a leg removed. The table's ‖w‖ first grows, as the "
    "upper states' values move up towards γ·v̂(7), and then shrinks towards 0 very slowly: "
    "its smallest eigenvalue is small."
)
with st.expander("The code of one update"):
    show_source(off_policy_td0_step)


st.subheader("Overestimation, and Double DQN")
st.markdown(
    "The max in y picks up noise upwards. If the network's estimates of the next actions "
    "are right on average but noisy, the largest of them is too large on average, "
    "$\\mathbb{E}[\\max_{a'} \\hat Q(s', a')] \\ge \\max_{a'} \\mathbb{E}[\\hat Q(s', a')]$, "
    "so every target is biased up and bootstrapping passes the bias from state to state "
    "(Thrun & Schwartz, 1993; van Hasselt, 2010). The target network does not fix this: θ⁻ "
    "is an older θ with the same kind of noise. **Double DQN** (van Hasselt, Guez & Silver, "
    "2016) lets the online network choose the next action and the target network value it:"
)
st.latex(
    r"y^{\text{Double}} = r + \gamma\,(1 - d)\; Q\big(s',\, \arg\max_{a'} Q(s', a'\,|\,"
    r"\theta)\,\big|\,\theta^-\big)"
)
st.markdown(
    "An action whose value is overestimated by chance in θ is then valued by θ⁻, whose "
    "errors are partly different, which reduces the bias. This page's DQN uses the original "
    "max target (`td_target` below). Lesson 9 meets the same problem in DDPG's critic."
)

# ------------------------------------------------------------------------- knobs
with st.sidebar:
    st.header("DQN settings")
    base = get_algo("dqn").config()
    replay = knob_widget(base, Knob("replay"), "dqn.replay")
    target_network = knob_widget(base, Knob("target_network"), "dqn.target_network")
    changes = {"replay": replay, "target_network": target_network}
    if not replay:  # no buffer to fill: learning starts at the first step
        changes["learning_starts"] = 0
    if target_network:
        changes["target_update_every"] = knob_widget(base, COPY_EVERY, "dqn.copy_every")
    changes |= knob_widgets(base, KNOBS, "dqn")
    seed = seed_input("dqn")
    settings_link()
config = make_config("dqn", **changes)


build = recipe(
    "dqn", ENV_ID, seed, eval_every=1_000, eval_episodes=5, callbacks=(Timeline, UpdateTracer)
)


# ---------------------------------------------------------------------- the run
def render(trainer: TrainerView) -> None:
    history = trainer.history
    st.caption(f"ε now: {trainer.agent.epsilon:.2f} (chance of a random action)")
    charts = (
        (viz.returns_chart(history, solve_threshold(ENV_ID)), "dqn.returns",
         "Grey: training episodes (with ε-exploration). Red: the greedy policy, mean over 5 "
         "fixed starts, every 1,000 steps. The dashed line is this course's mark for solved: "
         "a mean greedy return of −200 or better at an evaluation."),
        (viz.q_vs_mc_chart(history, "Q-network"), "dqn.q_vs_mc",
         "Blue: the network's Q(s, a), averaged over the steps of the greedy evaluation "
         "episodes. Orange: the discounted return those episodes collected from each step on. "
         "The episodes stop at the 200-step time limit but the task does not, so the return "
         "is completed there with γ^(T−t)·Q(s_T, greedy action), as the target y does; a "
         "perfect network would sit on the orange line. Blue above orange: the network "
         "expects more than it gets (overestimation)."),
        (viz.metric_chart(history, {"td_loss": "TD loss (Huber)"}, "Loss L(θ)", "loss",
                          log_y=True), "dqn.loss",
         "The Huber TD loss on the minibatches, averaged over 100 steps. With a target "
         "network it jumps just after each copy of θ⁻ (its goal y moved) and falls until the "
         "next one; without a target network the goal moves at every step."),
        (viz.metric_chart(history, {"target_dist": "‖θ − θ⁻‖"}, "Distance to the target "
                          "network", "parameter distance"), "dqn.target",
         "How far θ has moved since the last copy. It drops to 0 at every copy (a sawtooth "
         "when C is large); empty when the target network is off."),
    )  # fmt: skip
    chart_grid(charts, lambda fig, key: st.plotly_chart(fig, key=key))
    agent, past = agent_at("dqn", trainer)
    values, torque = viz.value_map_figures(probe.dqn_value_maps(agent, action_values(trainer.env)))
    left, right, replay = st.columns([5, 5, 3])
    left.plotly_chart(values, key="dqn.values")
    right.plotly_chart(torque, key="dqn.policy")
    with replay:
        greedy_replay("dqn", ENV_ID, past, trainer)
    when = f"as it was at step {past.step:,}" if past else "now"
    st.caption(
        f"The same two pictures as the Q-table of lesson 5, from the network {when}. There are "
        "no grey cells: the network gives an answer for every state, including those it never "
        "saw."
    )


def look_inside(trainer: TrainerView) -> None:
    """The replay buffer, and one update with its numbers (when paused or stepped)."""
    replay_contents("dqn", trainer, ENV_ID)
    torques = action_values(trainer.env)[:, 0]
    one_update("dqn", trainer, ENV_ID, lambda i: float(torques[i]))


st.subheader("Train it")
warmup = (
    f"The first {base.learning_starts:,} steps take random actions to fill the replay buffer."
    if replay
    else "With replay off there is no buffer to fill, so learning starts at the first step."
)
st.caption(
    "γ, the learning rate, ε and C apply while training runs. The action bins and the two "
    f"switches change the agent itself, so changing them starts a fresh run. {warmup} Try "
    "switching the target network off (or C = 1) and compare the predicted Q with the real "
    "returns."
)
if config is not None:
    drawings = [Drawing(render), Drawing(look_inside, LOOK_INSIDE_S)]
    live_trainer("dqn", build, config, drawings, settings={"seed": seed})

# --------------------------------------------------------------------- the math
st.subheader("The equations, beside the code that computes them")
equation_beside_code(
    r"\begin{aligned} y &= r + \gamma\,(1 - d)\max_{a'} Q(s', a'\,|\,\theta^-) \\"
    r" L(\theta) &= \frac{1}{N}\sum_i \ell\big(y_i - Q(s_i, a_i\,|\,\theta)\big) \end{aligned}",
    (DQNAgent.td_target, DQNAgent.td_loss),
    "d is `terminated`. With the target network off, `bootstrap_net` is the online network θ "
    "itself. `@torch.no_grad()` keeps y out of the gradient (the semi-gradient). ℓ is "
    "`F.smooth_l1_loss`, the Huber loss above.",
)  # fmt: skip
equation_beside_code(
    r"\theta^- \leftarrow \theta \quad \text{every } C \text{ steps}",
    (DQNAgent.update, DQNAgent.copy_target),
    "A hard, periodic copy. Between copies the target stands still, so the regression has a "
    "fixed goal for C steps.",
)  # fmt: skip
equation_beside_code(
    r"(s_i, a_i, r_i, s'_i, d_i)_{i=1}^{N} \sim \mathcal{U}(D)",
    Trainer._learn,
    "With replay on, a uniformly random minibatch of N transitions from the buffer; with it "
    "off, only the transition just seen (a batch of one).",
)  # fmt: skip
st.caption(
    "A note on the source report behind these lessons: its figure 6 is labelled “DGN”; it "
    "means DQN."
)
st.info(
    "DQN handles continuous *states* but still needs a finite list of *actions* to take "
    "$\\max_a$ over. Continuous torques need a policy that outputs the action itself: the "
    "next lesson learns a policy directly (policy gradients), and lesson 8 makes it a "
    "deterministic actor (DPG).",
    icon=":material/arrow_forward:",
)

experiments_section("dqn")
