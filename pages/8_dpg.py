"""Lesson 8: the deterministic policy gradient, seen as the actor climbing the critic's slope."""

import math

import numpy as np
import streamlit as st

from ddpg_core import results, viz
from ddpg_core.agents import DDPGAgent, get_algo
from ddpg_core.course import number
from ddpg_core.envs.views import ANGLE_GRIDS
from ddpg_core.evaluation import solve_threshold
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer
from ddpg_core.labs import probe
from ddpg_core.results import join, signed
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import recipe
from ddpg_core.ui import (
    Drawing,
    Knob,
    equation_beside_code,
    knob_widget,
    knob_widgets,
    live_trainer,
    make_config,
    seed_input,
)
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.experiment import experiments_section
from ddpg_core.ui.instruments import LOOK_INSIDE_S, agent_at, greedy_replay, one_update
from ddpg_core.ui.links import link_number, settings_link

require_app_navigation()

ENV_ID = "Pendulum-v1"
LRS = (1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
KNOBS = (
    Knob("gamma", options=(0.8, 0.9, 0.95, 0.98, 0.99, 0.995)),
    Knob("actor_lr", options=LRS),
    Knob("critic_lr", options=LRS),
    Knob("sigma", 0.0, 1.0, 0.05),
)
DEFAULTS = get_algo("dpg").config()
TAU = Knob("tau", options=(1e-3, 5e-3, 0.01, 0.05, 0.1, 0.5, 1.0))

st.title(f"{number('dpg')} · DPG: the deterministic policy gradient")
st.markdown(
    "Q-learning and DQN pick actions by $\\max_a Q(s, a)$, which needs a finite list of "
    "actions. **Policy optimisation** learns the policy itself instead. A **deterministic "
    "policy**, the *actor*, is a network $a = \\mu_\\theta(s)$ that outputs the torque "
    "directly, any value in $[-2, 2]$, in one forward pass. On this page $\\theta$ always "
    "means the actor's weights (lesson 9 writes $\\theta^\\mu$); the pendulum's angle is just "
    "called *angle*."
)

# ------------------------------------------------------------------ the objective
st.subheader("What the actor maximises")
st.markdown(
    "The actor's goal is the expected discounted return when it acts from the start states: "
    "$J(\\mu_\\theta)$. Grouping the rewards by the state they were earned in rewrites it as "
    "an average of the one-step reward over the states the actor visits, weighted by the "
    "**discounted state distribution** $\\rho^\\mu$: how often $\\mu_\\theta$ reaches $s$, "
    "a visit at time $t$ counting $\\gamma^t$."
)
st.latex(
    r"J(\mu_\theta) = \mathbb{E}\Big[\sum_{t=0}^{\infty} \gamma^t\, r_{t+1}\;\Big|\;"
    r"s_0 \sim p_0,\; a_t = \mu_\theta(s_t)\Big]"
    r" = \int_{\mathcal S} \rho^\mu(s)\, r\big(s, \mu_\theta(s)\big)\, ds"
)
with st.expander("The discounted state distribution $\\rho^\\mu$, precisely"):
    st.latex(
        r"\rho^\mu(s') = \int_{\mathcal S} \sum_{t=0}^{\infty} \gamma^t\, p_0(s)\,"
        r"p(s \to s', t, \mu)\, ds"
    )
    st.markdown(
        "$p_0$ is the distribution of start states, $p(s \\to s', t, \\mu)$ the density of "
        "being in $s'$ after $t$ steps from $s$ under $\\mu$, and $r(s, a) = \\mathbb E[r_{t+1} "
        "\\mid s_t = s, a_t = a]$ the expected reward (Silver et al., 2014, section 2). "
        "$\\rho^\\mu$ is not normalised: it integrates to $1/(1-\\gamma)$. Pendulum's 200-step "
        "limit is a cut, not an end, so the sum runs on, as the critic's target below "
        "assumes."
    )
st.markdown(
    "Changing $\\theta$ changes $J$ in two ways: through the actions $\\mu_\\theta(s)$ and "
    "through which states those actions lead to, $\\rho^\\mu$. The second depends on the "
    "environment's dynamics, unknown to a model-free agent. The **policy gradient "
    "theorems** say the gradient needs only the first, weighted by how good actions are."
)

# ------------------------------------------------------- stochastic, then its limit
st.subheader("Step 1: the stochastic policy gradient")
st.markdown(
    "Lesson 7 derived the **policy gradient theorem** for a **stochastic** policy "
    "$\\pi_\\theta(a \\mid s)$, a distribution over actions, with the log-derivative trick, "
    "and REINFORCE estimated it from sampled returns. With $\\rho^\\pi$, the discounted "
    "state distribution above with π in place of μ, it reads:"
)
st.latex(
    r"\nabla_\theta J(\pi_\theta) = \mathbb{E}_{s \sim \rho^\pi,\; a \sim \pi_\theta}"
    r"\Big[\nabla_\theta \log \pi_\theta(a \mid s)\; Q^\pi(s, a)\Big]"
)
st.markdown(
    "Try actions drawn from $\\pi_\\theta$, and make each one more probable in proportion to "
    "its value $Q^\\pi(s, a)$. No derivative of $\\rho^\\pi$ appears. The average runs over "
    "states **and** actions, so estimating it means sampling actions and averaging out "
    "their noise: lesson 7 measured that noise, with and without a baseline."
)
st.caption(
    "The report this course follows (section 3) writes ∇θ log πθ(s) · Q(s, a) for the actor's "
    "gradient. Two things are wrong: log π needs the action, log πθ(a | s), and this "
    "stochastic gradient is not the one a deterministic actor follows; that one comes next."
)

st.subheader("Step 2: shrink the noise to zero")
st.markdown(
    "Make the stochastic policy a narrow cloud around the actor: $a = \\mu_\\theta(s) + "
    "\\sigma\\varepsilon$ with $\\varepsilon \\sim \\mathcal N(0, 1)$. As $\\sigma \\to 0$ it "
    "becomes the deterministic actor, and Silver et al. (2014, Theorem 2) show that its "
    "gradient tends to the **deterministic policy gradient** (their Theorem 1):"
)
st.latex(
    r"\nabla_\theta J(\mu_\theta) = \mathbb{E}_{s \sim \rho^\mu}\Big[\,"
    r"\nabla_\theta\, \mu_\theta(s)\;\nabla_a Q^\mu(s, a)\big|_{a = \mu_\theta(s)}\Big]"
)
st.markdown(
    "Read it from the right. At a state $s$, look at $Q^\\mu(s, a)$ as a curve over the "
    "actions: its slope $\\nabla_a Q^\\mu$ at $a = \\mu_\\theta(s)$ says which way to move "
    "the action to be worth more. $\\nabla_\\theta \\mu_\\theta(s)$ then says how to change "
    "the weights to move the action that way: the chain rule. The average runs over states "
    "only, with no $\\log \\pi$ and no sampled actions, which is why it can need fewer "
    "samples, especially when an action has many dimensions (Silver et al., 2014)."
)
with st.expander("Why the limit is the slope of $Q^\\mu$ (a Gaussian policy, one action)"):
    st.markdown(
        "With $\\pi_\\theta(a \\mid s) = \\mathcal N(a;\\, \\mu_\\theta(s), \\sigma^2)$, "
        "$\\nabla_\\theta \\log \\pi_\\theta(a \\mid s) = \\nabla_\\theta \\mu_\\theta(s)\\,"
        "(a - \\mu_\\theta(s))/\\sigma^2 = \\nabla_\\theta \\mu_\\theta(s)\\,"
        "\\varepsilon/\\sigma$. "
        "The average over actions in step 1 is then, by Stein's lemma "
        "($\\mathbb E[\\varepsilon f(\\varepsilon)] = \\mathbb E[f'(\\varepsilon)]$ for "
        "$\\varepsilon \\sim \\mathcal N(0, 1)$):"
    )
    st.latex(
        r"\mathbb{E}_{\varepsilon}\Big[\nabla_\theta \mu_\theta(s)\,\frac{\varepsilon}{\sigma}"
        r"\,Q^\pi\big(s, \mu_\theta(s) + \sigma\varepsilon\big)\Big]"
        r" = \nabla_\theta \mu_\theta(s)\;\mathbb{E}_{\varepsilon}\Big[\nabla_a Q^\pi(s, a)"
        r"\big|_{a = \mu_\theta(s) + \sigma\varepsilon}\Big]"
        r"\;\xrightarrow{\;\sigma \to 0\;}\; \nabla_\theta \mu_\theta(s)\;"
        r"\nabla_a Q^\mu(s, a)\big|_{a = \mu_\theta(s)}"
    )
    st.markdown(
        "The stochastic gradient is the slope of $Q^\\pi$ averaged over the cloud of actions; "
        "as the cloud shrinks, it is the slope at its centre (and $\\rho^\\pi \\to \\rho^\\mu$, "
        "$Q^\\pi \\to Q^\\mu$). Theorem 2 proves this for a wide family of policies, under "
        "regularity conditions.\n\n"
        "**The order of the factors.** With $n$ weights and an action of $m$ numbers, "
        "$\\nabla_\\theta \\mu_\\theta(s)$ is an $n \\times m$ matrix (column $j$: the gradient "
        "of action component $j$) and $\\nabla_a Q$ an $m$-vector; their product is one "
        "number per weight. For the pendulum $m = 1$ and the order does not matter; for a "
        "robot with many joints it does (written the other way round, as the DDPG paper "
        "does in lesson 9, the Jacobian stands untransposed, $m \\times n$)."
    )

# ---------------------------------------------------------------- the critic
st.subheader("The critic learns $Q^\\mu$, the value of this actor")
st.markdown(
    "The gradient needs $Q^\\mu$, which nobody gives us. A second network, the *critic* "
    "$Q(s, a)$, learns it from transitions $(s, a, r, s')$ by TD regression on the Bellman "
    "**expectation** equation of the actor:"
)
st.latex(
    r"y = r + \gamma\,(1 - d)\,Q\big(s', \mu_\theta(s')\big), \qquad "
    r"L = \big(y - Q(s, a)\big)^2"
)
st.markdown(
    "This is **policy evaluation**, not Q-learning. DQN's target takes $\\max_{a'} Q(s', "
    "a')$ and learns $Q^*$; here there is no max over $a'$: the next action is the one the "
    "actor would take, $\\mu_\\theta(s')$, so the critic learns $Q^\\mu$ of the current "
    "actor. ($d = 1$ only where an episode truly ends; Pendulum never does, its time limit "
    "is a cut.) Critic and actor take turns, one evaluating, one improving: an "
    "**actor-critic**."
)
st.markdown(
    "**Another way to read the actor.** DQN takes $\\max_a Q(s, a)$ by scoring every action "
    "in its list. With a continuous action that max is an optimisation problem of its own, "
    "at every state. The actor learns to solve it once for all states: climbing the "
    "critic's slope, $\\mu_\\theta(s)$ moves toward an action where $Q(s, \\cdot)$ is "
    "highest (a local maximum: gradient ascent finds no other), so $Q(s, \\mu_\\theta(s))$ "
    "stands in for $\\max_a Q(s, a)$ in one forward pass. Spinning Up introduces DDPG this "
    "way. The critic evaluates the actor it has and the actor improves on that critic: "
    "lesson 3's generalized policy iteration, with both halves approximate and each "
    "taking one small step at a time."
)
with st.expander("When the critic's slope may stand in for $\\nabla_a Q^\\mu$: "
                 "compatible function approximation"):  # fmt: skip
    st.markdown(
        "The theorem above needs the slope of the true $Q^\\mu$; the actor follows the "
        "critic's slope $\\nabla_a Q^w$ instead ($w$: the critic's weights). Silver et al. "
        "(2014, Theorem 3) say when that changes nothing. A critic is **compatible** with "
        "$\\mu_\\theta$ if (1) its slope at the actor's action is linear in the actor's "
        "own gradient, $\\nabla_a Q^w(s, a)|_{a = \\mu_\\theta(s)} = "
        "\\nabla_\\theta \\mu_\\theta(s)^\\top w$, and (2) $w$ minimises the mean "
        "squared error between that slope and the true one, "
        "$\\mathbb E_{s \\sim \\rho^\\mu}\\big[\\lVert \\nabla_a Q^w - "
        "\\nabla_a Q^\\mu \\rVert^2\\big]$ at $a = \\mu_\\theta(s)$. Then the gradient "
        "with $\\nabla_a Q^w$ in place of $\\nabla_a Q^\\mu$ is exactly the true one. "
        "Condition 1 holds for every critic of the form"
    )
    st.latex(
        r"Q^w(s, a) = \big(a - \mu_\theta(s)\big)^\top \nabla_\theta \mu_\theta(s)^\top w"
        r" + V^v(s)"
    )
    st.markdown(
        "linear in the features $\\nabla_\\theta \\mu_\\theta(s)\\,(a - "
        "\\mu_\\theta(s))$, with any baseline $V^v(s)$: it describes only how much better "
        "or worse it is to move a little away from the actor's action. Condition 2 asks "
        "for a regression onto the true slope, which no agent observes; the paper's own "
        "COPDAC algorithms learn $w$ by off-policy TD instead (Q-learning in COPDAC-Q, "
        "gradient Q-learning in COPDAC-GQ), and so satisfy it at best approximately.\n\n"
        "**The caveat.** This page's critic, like DDPG's, is a neural network fitted to TD "
        "targets for Q *values*, not a compatible critic fitted to slopes. Its slope can be "
        "wrong where its values are nearly right: a network can fit the values of the "
        "actions it has seen and still tilt the wrong way between them, and the actor "
        "follows the tilt. Nothing then guarantees that an actor step climbs $J$; what "
        "makes DDPG work is measured, not proved (the runs below and in lessons 9 and 10)."
    )

# ---------------------------------------------------------------- off-policy
st.subheader("Off-policy: learning from what exploration did")
st.markdown(
    "A deterministic actor never tries anything but $\\mu_\\theta(s)$, so the agent acts "
    "with a **behaviour policy** $\\beta$ instead: the actor's torque plus exploration "
    f"noise (by default Ornstein-Uhlenbeck noise with σ = {DEFAULTS.sigma} of half the "
    "torque range; lesson 9 explains it). The states it visits follow $\\rho^\\beta$, "
    "not $\\rho^\\mu$. "
    "**Off-policy DPG** (Silver et al., 2014, section 4.2) averages the same gradient over "
    "those states:"
)
st.latex(
    r"\nabla_\theta J_\beta(\mu_\theta) \approx \mathbb{E}_{s \sim \rho^\beta}\Big[\,"
    r"\nabla_\theta\, \mu_\theta(s)\;\nabla_a Q^\mu(s, a)\big|_{a = \mu_\theta(s)}\Big]"
)
st.markdown(
    "**No importance weights.** An off-policy *stochastic* gradient has to reweight each "
    "action $\\beta$ took by $\\pi_\\theta(a \\mid s) / \\beta(a \\mid s)$. The deterministic "
    "gradient has no average over actions: it evaluates the slope at $\\mu_\\theta(s)$, "
    "computed, whatever action $\\beta$ took there. The critic's target also uses "
    "$\\mu_\\theta(s')$, not the next action $\\beta$ took. So the update can use states "
    "any behaviour visited: the one just visited, or a **minibatch** from a replay buffer, "
    "visited by older versions of $\\beta$. That is why DDPG may learn from replay "
    "(lesson 9), with two costs. What it climbs is $J_\\beta$, the actor's value over the "
    "behaviour's states, and only approximately (the ≈, below). And the slope is the "
    "critic's at $a = \\mu_\\theta(s)$, which the critic knows only where the buffer holds "
    "actions near it: far from them, its slope is extrapolation (Fujimoto et al., 2019)."
)
st.caption(
    "$J_\\beta(\\mu_\\theta)$ averages the actor's value $V^\\mu$ over the behaviour's "
    "states. The ≈: as Degris et al. (2012) do for stochastic policies, Silver et al. drop a "
    "term that depends on $\\nabla_\\theta Q^\\mu(s, a)$."
)
st.markdown("In code, the expectation is an average over the $N$ states $s_i$ of an update:")
st.latex(
    r"\nabla_\theta J \approx \frac{1}{N}\sum_{i=1}^{N} \nabla_\theta\, \mu_\theta(s_i)\;"
    r"\nabla_a Q(s_i, a)\big|_{a = \mu_\theta(s_i)}"
)

# ------------------------------------------------------------------------- knobs
with st.sidebar:
    st.header("DPG settings")
    base = get_algo("dpg").config()
    replay = knob_widget(base, Knob("replay"), "dpg.replay")
    targets = knob_widget(base, Knob("target_networks"), "dpg.target_networks")
    changes = {"replay": replay, "target_networks": targets}
    if targets:
        changes["tau"] = knob_widget(base, TAU, "dpg.tau")
    changes |= knob_widgets(base, KNOBS, "dpg")
    seed = seed_input("dpg")
config = make_config("dpg", "replay" if replay else None, **changes)  # with DDPG's buffer


build = recipe(
    "dpg", ENV_ID, seed, eval_every=1_000, eval_episodes=5, callbacks=(Timeline, UpdateTracer)
)


# ---------------------------------------------------------------------- the run
def render(trainer: TrainerView) -> None:
    agent, past = agent_at("dpg", trainer)
    cut = probe.critic_slice(agent, obs)
    left, right = st.columns(2)
    left.plotly_chart(viz.q_slice_chart(cut), key="dpg.slice")
    direction = "larger" if cut.dq_da > 0 else "smaller"
    when = f"At step {past.step:,}, at this state" if past else "At this state"
    left.caption(
        f"{when} the actor chooses μ(s) = {cut.mu:.2f} and the critic's slope there is "
        f"∂Q/∂a = {cut.dq_da:.3g}: the gradient at this state points toward {direction} "
        "torques (the green arrow). An update averages the gradient over the states it "
        "samples (online: only the one just visited), so μ at this state moves only as far "
        "as the network generalises from those. The critic learns too: the curve moves."
    )
    right.plotly_chart(
        viz.returns_chart(trainer.history, solve_threshold(ENV_ID)), key="dpg.returns"
    )
    right.caption(
        "Grey: training episodes (with exploration noise). Red: the greedy actor's mean return "
        "on 5 fixed starts, every 1,000 steps. Solved, this course's convention: a red point "
        "at −200 or better."
    )
    losses, replay = st.columns([3, 1])
    losses.plotly_chart(viz.losses_chart(trainer.history), key="dpg.losses")
    with replay:
        greedy_replay("dpg", ENV_ID, past, trainer)


def look_inside(trainer: TrainerView) -> None:
    """One update with its numbers (when paused or stepped)."""
    one_update("dpg", trainer, ENV_ID)


ONLINE = results.load("online_dpg")


def online_outcome() -> str:
    """What the committed online-DPG runs did, in words (after "yet" or "and")."""
    solved, n = ONLINE["values"]["solved"], len(ONLINE["seeds"])
    if solved == 0:
        return f"yet online DPG **did not learn Pendulum on any of {n} seeds**"
    if solved < n:
        return f"yet online DPG **learned Pendulum on only {solved} of {n} seeds**"
    return f"and online DPG **learned Pendulum on all {n} seeds**"


def _listed(key: str) -> str:
    return join([signed(run[key]) for run in ONLINE["values"]["runs"]])


st.subheader("Train it: online DPG")
st.markdown(
    "This page's actor-critic starts **online**: after every step, one critic step and one "
    "actor step on the transition just seen ($N = 1$), with the target $y$ computed by the "
    "very networks being updated. The actor follows the deterministic policy gradient with "
    "the critic's slope $\\nabla_a Q$ in place of $\\nabla_a Q^\\mu$ (exact for a "
    "*compatible* critic fitted to that slope, Silver et al., 2014, section 4.3; a neural "
    f"critic fitted to Q values is at best close), {online_outcome()}. We "
    f"measured it on seeds 0 to {len(ONLINE['seeds']) - 1} for {ONLINE['settings']['steps']:,} "
    f"steps each (`python -m ddpg_core reproduce online_dpg`, greedy evaluations on "
    f"{ONLINE['settings']['eval_starts']} fixed starts every "
    f"{ONLINE['settings']['eval_every']:,} steps): best mean returns "
    f"{_listed('best')}, final {_listed('final')}. Random actions average "
    f"{signed(results.value('return_scale', 'random_mean'))} (Home's return scale); solved "
    f"is {signed(solve_threshold(ENV_ID))}."
)
st.markdown(
    "Consecutive transitions are nearly the same state, so each update pulls both networks "
    "toward one small region of the state space, and every critic step moves its own "
    "target. Train it and watch the returns and the critic's loss. Then switch on the "
    "**replay buffer** and the **target networks** in the sidebar: with both on, this is "
    "DDPG's algorithm (lesson 9) with this page's learning rates and noise. The experiments "
    "at the end of the page measure what each switch does."
)
if config is not None and config.replay:
    st.caption(
        f"With replay on, the buffer keeps {config.buffer_size:,} transitions, each update "
        f"uses a random minibatch of {config.batch_size}, and the first "
        f"{config.learning_starts:,} steps use random actions to fill it (DDPG's settings)."
    )

# ------------------------------------------------------------- the state to look at
st.markdown(
    "**Pick a state to look at.** Below the buttons, the critic's $Q(s, \\cdot)$ at this "
    "state is drawn over the whole action range, updated as training runs."
)
angle_col, velocity_col, scene_col = st.columns([2, 2, 1], vertical_alignment="center")
link_number("angle", "dpg.theta", -math.pi, math.pi, 0.5)
theta = angle_col.slider(
    "angle (rad)", -math.pi, math.pi, 0.5, 0.05, key="dpg.theta", format="%.2f",
    help="0 is upright, ±π hanging down. The state whose Q(s, ·) is drawn.",
)  # fmt: skip
link_number("velocity", "dpg.thetadot", -8.0, 8.0, 0.0)
thetadot = velocity_col.slider(
    "angular velocity (rad/s)", -8.0, 8.0, 0.0, 0.1, key="dpg.thetadot",
    help="Positive is counter-clockwise.",
)  # fmt: skip
settings_link()
state = np.array([theta, thetadot])
scene_col.plotly_chart(viz.scene_figure(ENV_ID, state).update_layout(height=180), key="dpg.scene")
obs = ANGLE_GRIDS[ENV_ID].obs(np.array([theta]), np.array([thetadot]))[0]
if config is not None:
    drawings = [Drawing(render), Drawing(look_inside, LOOK_INSIDE_S)]
    live_trainer("dpg", build, config, drawings, settings={"seed": seed})

# --------------------------------------------------------------------- the math
st.subheader("The actor update, beside the code that computes it")
equation_beside_code(
    r"\nabla_{\theta} J \approx \frac{1}{N}\sum_i \nabla_{\theta}\, \mu_\theta(s_i)\,"
    r"\nabla_a Q(s_i, a)\big|_{a=\mu_\theta(s_i)}",
    DDPGAgent.actor_loss,
    "Autograd does the chain rule: minimising −Q(s, μ(s)) with the critic frozen sends "
    "∂Q/∂a back through μ into θ. N = 1 online; with replay, N is the minibatch size. The "
    "code is DDPG's: DPG is DDPGAgent with replay and target networks switched off.",
)  # fmt: skip
equation_beside_code(
    r"\begin{aligned} y &= r + \gamma\,(1 - d)\,Q(s', \mu_\theta(s')) \\"
    r" L &= \big(y - Q(s, a)\big)^2 \end{aligned}",
    (DDPGAgent.critic_target, DDPGAgent.critic_loss),
    "The critic's TD regression. Without target networks Q and μ bootstrap from themselves; "
    "with them, from the slow copies Q′ and μ′.",
)  # fmt: skip

experiments_section("dpg")
