"""Lesson 9: DDPG, the full algorithm, trained live on four continuous-control tasks."""

import dataclasses
from functools import partial

import streamlit as st

from ddpg_core import results, viz
from ddpg_core.agents import DDPGAgent, get_algo
from ddpg_core.agents.ddpg import make_noise, preset_for
from ddpg_core.callbacks import NoiseTrace, StateRecorder
from ddpg_core.course import number
from ddpg_core.envs import BALANCE_ID, SWINGUP_ID
from ddpg_core.envs.views import ANGLE_GRIDS
from ddpg_core.evaluation import solve_threshold
from ddpg_core.exploration import OrnsteinUhlenbeckNoise
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer
from ddpg_core.labs import probe
from ddpg_core.results.cart_presets import balance_sentence, swingup_sentence
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import Trainer, recipe, replay_buffer
from ddpg_core.ui import (
    Drawing,
    Knob,
    Step,
    chart_grid,
    equation_beside_code,
    knob_widget,
    knob_widgets,
    live_chart,
    live_trainer,
    make_config,
    pseudocode_beside_code,
    pseudocode_outline,
    seed_input,
    session_memo,
)
from ddpg_core.ui.checkpoints import checkpoint_panel
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.experiment import experiments_section
from ddpg_core.ui.instruments import (
    LOOK_INSIDE_S,
    agent_at,
    greedy_replay,
    one_update,
    replay_contents,
)
from ddpg_core.ui.links import link_choice, settings_link

require_app_navigation()

ENVS = {
    "Pendulum-v1": "Pendulum swing-up (gymnasium)",
    BALANCE_ID: "Cart-pole balance (pymunk)",
    SWINGUP_ID: "Cart-pole swing-up (pymunk)",
    "InvertedPendulum-v5": "Inverted pendulum (MuJoCo)",
}
PRESETS = ("fast", "cart", "paper")
LRS = (1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
TAU = Knob("tau", options=(1e-4, 5e-4, 1e-3, 5e-3, 0.01, 0.03, 0.05, 0.1, 0.5, 1.0))
COPY_EVERY = Knob("target_copy_every", options=(10, 100, 500, 1_000, 2_000, 5_000))
TARGETS = {"soft": "soft update every step (τ)", "copy": "hard copy every C updates"}
KNOBS = (
    Knob("gamma", options=(0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.999)),
    Knob("actor_lr", options=LRS),
    Knob("critic_lr", options=LRS),
    Knob("batch_size", options=(16, 32, 64, 128, 256)),
    Knob("buffer_size", options=(1_000, 10_000, 100_000, 1_000_000)),
    Knob("hidden_sizes", options=((32, 32), (64, 64), (128, 128), (256, 256), (400, 300))),
    Knob("batch_norm"),
)
NOISES = {"ou": "Ornstein-Uhlenbeck", "gaussian": "Gaussian"}
REPLAY_S = 5.0  # longest replay of an episode, in seconds
# While training, the returns and the replay redraw every second, and the charts under them
# every DIAGNOSTICS_S seconds (each costs the browser ~0.1 s to redraw, and the server's
# Python, which the trainer shares, a few ms to send even unchanged).
RETURNS_S, DIAGNOSTICS_S = 1.0, 2.0

st.title(f"{number('ddpg')} · DDPG: Deep Deterministic Policy Gradient")
st.markdown(
    "DDPG (Lillicrap et al., 2015) is the **DPG** actor-critic of lesson 8 with the two "
    "stabilisers **DQN** brought to Q-learning (lesson 6): a **replay buffer** that breaks "
    "the correlation between consecutive transitions, and **target networks** $Q'$ and "
    "$\\mu'$ that keep the critic's regression target from chasing itself. It is model-free "
    "and off-policy, and its actor outputs a continuous action directly: no $\\max_a$ over "
    "actions is needed, which is what makes Q-learning hard in continuous action spaces."
)

ALGORITHM_1 = (
    Step(r"Randomly initialize critic $Q(s, a|\theta^Q)$ and actor $\mu(s|\theta^\mu)$",
         DDPGAgent.__init__),
    Step(r"Initialize target networks $Q'$ and $\mu'$: $\theta^{Q'} \leftarrow \theta^Q$, "
         r"$\theta^{\mu'} \leftarrow \theta^\mu$", DDPGAgent.__init__),
    Step("Initialize replay buffer $R$", replay_buffer),
    Step("**for** episode = 1, M **do**"),
    Step(r"Initialize a random process $\mathcal N$ for action exploration",
         (make_noise, DDPGAgent.start_episode), indent=1),
    Step("Receive initial observation state $s_1$", Trainer._start_episode, indent=1),
    Step("**for** t = 1, T **do**", Trainer._step, indent=1),
    Step(r"Select action $a_t = \mu(s_t|\theta^\mu) + \mathcal N_t$ "
         "(for the first steps: random actions, to fill $R$)",
         (Trainer._behaviour_action, DDPGAgent.act), indent=2),
    Step("Execute $a_t$, observe reward $r_t$ and new state $s_{t+1}$", Trainer._step, indent=2),
    Step("Store transition $(s_t, a_t, r_t, s_{t+1})$ in $R$", Trainer._step, indent=2),
    Step("Sample a random minibatch of $N$ transitions from $R$", Trainer._learn, indent=2),
    Step("Then one learning step, in this order:", DDPGAgent.update, indent=2),
    Step(r"Set $y_i = r_i + \gamma Q'(s_{i+1}, \mu'(s_{i+1}|\theta^{\mu'})|\theta^{Q'})$",
         DDPGAgent.critic_target, indent=2),
    Step(r"Update critic by minimizing $L = \frac{1}{N}\sum_i (y_i - Q(s_i, a_i|\theta^Q))^2$",
         DDPGAgent.critic_loss, indent=2),
    Step("Update the actor using the sampled policy gradient", DDPGAgent.actor_loss, indent=2),
    Step(r"Update the target networks: $\theta' \leftarrow \tau\theta + (1-\tau)\theta'$"
         " (with C set: copy every C updates)",
         DDPGAgent.update_targets, indent=2),
    Step("**end for**", indent=1),
    Step("**end for**"),
)  # fmt: skip
st.subheader("Algorithm 1, the whole of DDPG")
st.markdown(
    "The paper's pseudocode, line by line. Beside each line: the function of `ddpg_core` "
    "that does it (the trainer below runs exactly these). The rest of the page opens each "
    "piece: train it, then read the equations."
)
pseudocode_outline("Algorithm 1: DDPG (Lillicrap et al., 2015)", ALGORITHM_1)
with st.expander("Each line beside the code that implements it"):
    pseudocode_beside_code("Algorithm 1: DDPG", ALGORITHM_1)
st.caption(
    "Symbols: $\\theta^\\mu$ and $\\theta^Q$ are the networks' weights and "
    "$\\theta^{\\mu'}, \\theta^{Q'}$ their targets' (θ′ for both); θ alone, on the maps "
    "below, is the pendulum's (on a cart-pole, the pole's) angle; θ_OU is the noise's "
    "mean-reversion rate. $d_i$ is 1 when transition i ended the episode by termination "
    "(not by the time limit)."
)


# ------------------------------------------------------------------------- knobs
def preset_for_env() -> None:
    """When the learner picks another environment, pick its preset too (the paper's stays)."""
    if st.session_state.get("ddpg.preset") != "paper":
        st.session_state["ddpg.preset"] = preset_for(st.session_state["ddpg.env"])


with st.sidebar:
    st.header("DDPG settings")
    link_choice("env", "ddpg.env", list(ENVS))
    env_id = st.selectbox(
        "Environment", list(ENVS), format_func=ENVS.get, key="ddpg.env", on_change=preset_for_env
    )
    link_choice("preset", "ddpg.preset", PRESETS, preset_for(env_id))
    preset = st.radio(
        "Preset", PRESETS, PRESETS.index(preset_for(env_id)), horizontal=True,
        key="ddpg.preset",
        help="fast: small networks tuned to solve Pendulum in a few seconds on a CPU. "
        "cart: the same networks with γ = 0.99, τ = 0.005, both learning rates 10⁻³, noise "
        "σ = 0.3 and 1,000 random steps first: the cart-poles' preset, picked when you "
        "choose one. "
        "paper: the paper's 400-300 networks, τ = 0.001, OU noise, L2 on the critic (slow here).",
    )  # fmt: skip
    base = get_algo("ddpg").config(preset)
    prefix = f"ddpg.{preset}"
    noise = knob_widget(
        base, Knob("noise", options=tuple(NOISES), fmt=NOISES.get), f"{prefix}.noise"
    )
    changes = {
        "noise": noise,
        "sigma": knob_widget(base, Knob("sigma", 0.0, 1.0, 0.05), f"{prefix}.sigma"),
    }
    if noise == "ou":
        changes["theta"] = knob_widget(base, Knob("theta", 0.0, 1.0, 0.05), f"{prefix}.theta")
    link_choice("targets", f"{prefix}.targets", list(TARGETS))
    targets = st.radio(
        "Target networks", list(TARGETS), format_func=TARGETS.get, key=f"{prefix}.targets",
        help="DDPG moves its targets a little every step (τ). The report says they are copied "
        "every C steps, as in DQN: try both. Applies while training runs.",
    )  # fmt: skip
    if targets == "soft":
        changes["tau"] = knob_widget(base, TAU, f"{prefix}.tau")
    else:
        changes["target_copy_every"] = knob_widget(
            dataclasses.replace(base, target_copy_every=500), COPY_EVERY, f"{prefix}.copy_every"
        )
    changes |= knob_widgets(base, KNOBS, prefix)
    seed = seed_input("ddpg")
    settings_link()
config = make_config("ddpg", preset, **changes)


# What the cart preset's committed runs measured (ddpg_core/results/cart_presets.py)
CART_RUNS = {
    BALANCE_ID: lambda: balance_sentence(results.load("cart_balance")),
    SWINGUP_ID: lambda: swingup_sentence(results.load("cart_swingup")),
}

# evaluation as bench/time_to_solve.py does it: every 500 steps, 10 fixed starts
INSTRUMENTS = (StateRecorder, NoiseTrace, Timeline, UpdateTracer)  # what this page draws
build = recipe("ddpg", env_id, seed, callbacks=INSTRUMENTS)


# ---------------------------------------------------------------------- the run
def returns_and_replay(trainer: TrainerView) -> None:
    """The returns chart (made again only at a new episode or evaluation) and the replay."""
    history, run = trainer.history, id(trainer)
    left, right = st.columns([3, 2])
    with left:
        live_chart("ddpg.returns", (run, len(history.episodes), len(history.evals)),
                   lambda: viz.returns_chart(history, solve_threshold(env_id)))  # fmt: skip
    left.caption(
        "Grey: each training episode, noise included. Red: the greedy actor (no noise) on 10 "
        f"fixed starts, every 500 steps. The dashed line is what counts as solved: a mean "
        f"return of {solve_threshold(env_id):,.0f}."
    )
    if env_id in CART_RUNS and config == get_algo("ddpg").config("cart"):  # as measured
        left.caption(CART_RUNS[env_id]())
    with right:
        replay(trainer)


def diagnostics(trainer: TrainerView) -> None:
    """What the critic, the losses, the targets and the noise do, and both networks' maps."""
    history, run = trainer.history, id(trainer)
    logged = (run, len(history.metrics.get("step", ())))
    charts = (
        (viz.q_vs_mc_chart, (run, len(history.evals)), "Blue: the critic's Q(s, a) along the "
         "greedy evaluation episodes. Orange: the discounted return actually collected from the "
         "same states; where the task's time limit (200 steps on Pendulum, 500 on the "
         "cart-poles, 1,000 on InvertedPendulum) cuts an episode it adds γ^(T−t) Q(s_T, "
         "μ(s_T)), as the critic's own target does. A right critic lies on it; blue above "
         "orange is overestimation (the paper's figure 3 asks the same question)."),
        (viz.losses_chart, logged, "The critic loss is the mean squared TD error. It never "
         "reaches 0: its target moves, a network of this size cannot fit Q exactly, and each "
         "minibatch is another sample of transitions. The actor loss is −Q(s, μ(s)) on the "
         "minibatch: it tracks the critic's scale, not how good the policy is. On Pendulum, "
         "whose rewards are negative, it usually rises first, while the critic learns how "
         "negative the returns are, then falls as they improve; on the cart-poles and "
         "InvertedPendulum, whose rewards are positive, it falls as Q grows."),
        (viz.target_distance_chart, logged, "How far the targets θ′ trail the online weights "
         "θ. Small τ: far behind, slow and steady. τ = 1: the targets are the online networks "
         "(distance 0). A hard copy every C updates: a saw tooth, back to 0 at each copy."),
        (viz.noise_chart, (run, trainer.steps), "Ornstein-Uhlenbeck noise wanders smoothly "
         "(θ_OU pulls it back to 0, σ sets the kicks); Gaussian noise is drawn afresh every "
         "step."),
    )  # fmt: skip
    data = {viz.noise_chart: trainer.callback(NoiseTrace).points}  # the others draw the History
    chart_grid(charts, lambda chart, token: live_chart(
        f"ddpg.{chart.__name__}", token, partial(chart, data.get(chart, history))
    ))  # fmt: skip
    heatmaps(trainer)


def replay(trainer: TrainerView) -> None:
    """The latest finished episode as a looping GIF, swapped for a newer one every few seconds."""
    episodes = trainer.history.episodes
    st.markdown("**Latest training episode**")
    if not episodes:
        st.info("The latest finished episode will play here.")
        return

    def draw() -> tuple[bytes, str]:
        states = trainer.callback(StateRecorder).last_episode_states
        gif, speed = viz.episode_gif(env_id, states, max_s=REPLAY_S)
        note = (
            f"Episode {len(episodes)}: return {episodes[-1]['return']:.0f} in {len(states)} steps"
        )
        return gif, note + (f", played {speed:.1f}× faster" if speed > 1.05 else "")

    token = (id(trainer), len(episodes))
    gif, caption = session_memo("ddpg.replay", token, draw, min_interval_s=REPLAY_S)
    st.image(gif, caption=caption)


def heatmaps(trainer: TrainerView) -> None:
    """Actor and critic on a grid of states, now or at a past evaluation (the timeline),
    drawn anew when the networks shown have changed; beside them that time's greedy episode."""
    agent, past = agent_at("ddpg", trainer)
    token = (id(trainer), past.step if past else trainer.updates)
    maps = session_memo("ddpg.maps", token, lambda: map_figures(agent))
    columns = st.columns([5, 5, 3])
    for col, name, figure in zip(columns[:2], ("mu", "q"), maps, strict=True):
        col.plotly_chart(figure, key=f"ddpg.{name}_map")
    with columns[2]:
        greedy_replay("ddpg", env_id, past, trainer)
    grid = ANGLE_GRIDS[env_id]
    whose = "the pole's " if grid.subject else ""
    plane = f"{whose}angle θ and angular velocity θ̇"
    when = f"as they were at step {past.step:,}" if past else "as they are now"
    st.caption(
        f"Both networks {when}, evaluated on a grid over {plane}"
        + (f", with the {grid.note}" if grid.note else "")
        + ". Watch the actor's map organise into bands as it learns where to push."
    )  # fmt: skip


def map_figures(agent: DDPGAgent) -> tuple:
    return viz.actor_critic_map_figures(probe.actor_critic_maps(agent, env_id))


def look_inside(trainer: TrainerView) -> None:
    """The replay buffer, and one update with its numbers (when paused or stepped)."""
    replay_contents("ddpg", trainer, env_id)
    one_update("ddpg", trainer, env_id)


st.subheader("Train it")
st.caption(
    "τ (or C), γ, the noise and the learning rates apply while training runs: move them and "
    "watch the charts. The environment, preset, batch normalisation, buffer size and network "
    "width need new networks, so changing them starts a fresh run."
)
if config is not None:
    live_trainer(
        "ddpg",
        build,
        config,
        [
            Drawing(returns_and_replay, RETURNS_S),
            Drawing(diagnostics, DIAGNOSTICS_S),
            Drawing(look_inside, LOOK_INSIDE_S),
        ],
        settings={"environment": ENVS[env_id], "preset": preset, "seed": seed},
    )

# --------------------------------------------------------------------- the math
st.subheader("The equations, beside the code that computes them")
equation_beside_code(
    r"\begin{aligned}y_i = r_i &+ \gamma\,(1 - d_i)\\"
    r"&\cdot Q'\!\left(s_{i+1}, \mu'(s_{i+1}\,|\,\theta^{\mu'})\,\middle|\,\theta^{Q'}\right)"
    r"\end{aligned}",
    DDPGAgent.critic_target,
    "The target uses the **target networks** Q′ and μ′. (The report's section 5 writes the "
    "online Q and μ here: that is the unstable version DDPG avoids.) $d_i = 1$ only when the "
    "episode terminated; an episode cut by a time limit still bootstraps.",
)  # fmt: skip
equation_beside_code(
    r"L(\theta^Q) = \frac{1}{N}\sum_i \left(y_i - Q(s_i, a_i\,|\,\theta^Q)\right)^2",
    DDPGAgent.critic_loss,
    "Regression of Q towards y on a minibatch of N transitions from the replay buffer.",
)  # fmt: skip
equation_beside_code(
    r"\begin{aligned}\nabla_{\theta^\mu} J &\approx \frac{1}{N}\sum_i "
    r"\nabla_a Q(s, a\,|\,\theta^Q)\big|_{s=s_i,\,a=\mu(s_i)}\\"
    r"&\qquad\cdot\,\nabla_{\theta^\mu}\mu(s\,|\,\theta^\mu)\big|_{s_i}\end{aligned}",
    DDPGAgent.actor_loss,
    "The deterministic policy gradient: the critic's slope ∂Q/∂a, chained into the actor's "
    "weights. There is no ∇ log π: that term belongs to the *stochastic* policy gradient, "
    "which the report's section 3 writes by mistake. The paper writes the factors in this "
    "order, ∂Q/∂a as a row of m numbers (one per action component) times the m × n "
    "Jacobian of μ (n weights); lesson 8 writes Silver et al.'s, ∇θμ · ∇ₐQ, with that "
    "Jacobian transposed (n × m) times ∂Q/∂a as a column. The same n numbers, one per "
    "weight.",
)  # fmt: skip
equation_beside_code(
    r"\begin{aligned}\theta^{Q'} &\leftarrow \tau\,\theta^{Q} + (1-\tau)\,\theta^{Q'}\\"
    r"\theta^{\mu'} &\leftarrow \tau\,\theta^{\mu} + (1-\tau)\,\theta^{\mu'}\end{aligned}",
    DDPGAgent.update_targets,
    "Soft updates after **every** learning step (one fused in-place lerp over all the target "
    "weights, called from `DDPGAgent.update`). With τ = 0.001 the targets trail by about "
    "1/τ = 1,000 updates. DQN copies its target every C steps; the report's closing "
    "paragraph of section 5 says DDPG does so too, but it does not. The sidebar's *hard "
    "copy every C updates* lets you try the report's version.",
)  # fmt: skip
equation_beside_code(
    r"\begin{aligned}a_t &= \operatorname{clip}\!\big(\mu(s_t\,|\,\theta^\mu)"
    r" + h\,\mathcal{N}_t,\ a_{\min},\ a_{\max}\big)\\"
    r"\mathcal{N}_{t+1} &= (1 - \theta_{OU}\,\Delta t)\,\mathcal{N}_t"
    r" + \sigma\sqrt{\Delta t}\;\varepsilon_t,\quad \varepsilon_t \sim \mathcal{N}(0, 1)"
    r"\end{aligned}",
    (DDPGAgent.act, OrnsteinUhlenbeckNoise.__call__),
    "Exploration adds noise to the deterministic action, scaled by h, half the action range "
    "(2 N·m on Pendulum), and clips the sum to the range. The paper's Ornstein-Uhlenbeck "
    "noise is correlated in time, which the paper argues suits inertial systems like a "
    "pendulum (TD3 and Spinning Up use uncorrelated Gaussian noise instead, and on Pendulum "
    "this course's fast preset does, and learns; so does its σ = 0 experiment); here Δt = 1 "
    "env step, so it wanders with a spread of σ/√(2θ_OU − θ_OU²), about 0.38 for the "
    "paper's θ_OU = 0.15, σ = 0.2. The fast preset uses Gaussian noise instead, "
    "$\\mathcal{N}_t = \\sigma\\varepsilon_t$, drawn afresh every step (σ = 0.1; the cart "
    "preset's σ = 0.3: a cart-pole's policy must learn to bring the cart back, and wider "
    "noise shows it more states away from where it holds the pole).",
)  # fmt: skip

st.subheader("What else the paper used")
st.markdown(
    "- **Batch normalisation**, so one set of hyperparameters works across tasks whose "
    "observations have very different scales (the sidebar's *batch normalisation*). The "
    "paper normalises the state input, every layer of the actor and the critic's layers "
    "before the action joins. This code (`ddpg_core/nets.py`) normalises each hidden "
    "layer's output (the actor's, and the critic's layer before the action) but not the "
    "raw state. Batch norm also acts in two modes: while learning it uses each "
    "minibatch's own statistics, while acting and evaluating running averages of them, so "
    "the actor that acts is not exactly the one the last gradient step moved.\n"
    "- **Random actions first?** Not in the paper's Algorithm 1: it acts with μ + 𝒩 from "
    "the first step. Uniformly random actions for the first steps, to fill the buffer, "
    "are Spinning Up's addition, as in this course's presets (500 steps on Pendulum); the "
    "*paper* preset keeps 64, only enough for its first minibatch.\n"
    "- **Small final layers**: the last layers of actor and critic start from "
    "U(−3·10⁻³, 3·10⁻³), so the first actions and Q values are near zero "
    "(`ddpg_core/nets.py`, `FINAL_LAYER_BOUND`); the other layers from "
    "U(−1/√f, 1/√f), f the layer's fan-in.\n"
    "- **L2 weight decay 10⁻² on the critic**, 400-300 hidden units, the action entering "
    "the critic at its second layer, Adam with learning rates 10⁻⁴ (actor) and 10⁻³ "
    "(critic), τ = 0.001, minibatches of 64 and a buffer of 10⁶: the *paper* preset."
)
st.subheader("What DDPG gets wrong, and what came after")
st.markdown(
    "The critic's target takes Q′ at the action μ′ picks, and the actor is trained to pick "
    "actions the critic rates highly, so errors that make Q too high are sought out and "
    "kept: Fujimoto et al. (2018) measured that DDPG's value estimates **overestimate** the "
    "true returns, as the max in Q-learning does (lesson 6). Their **TD3** changes three "
    "things: two critics and the smaller of their targets (*clipped double Q*), actor and "
    "target updates only every second critic update (*delayed policy updates*), and noise "
    "added to μ′(s′) in the target (*target policy smoothing*). Watch the critic-vs-return "
    "chart above: is the blue line above the orange one? Lesson 11 trains TD3 beside DDPG "
    "on a MuJoCo cart-pole, so you can see what the three changes do."
)
with st.expander("SAC, the other successor (not trained in this course)"):
    st.markdown(
        "**Soft Actor-Critic** (Haarnoja et al., 2018) keeps DDPG's shape, an off-policy "
        "actor-critic with a replay buffer and soft-updated targets, uses two critics and "
        "the smaller of their values, as TD3 does, but goes back to a **stochastic** actor: "
        "a Gaussian over actions whose mean and spread the network outputs, squashed by "
        "tanh into the action range. It maximises the expected return plus an **entropy** "
        "bonus, $\\mathbb E_\\pi\\big[\\sum_t \\gamma^t \\big(r_{t+1} + \\alpha\\, "
        "\\mathcal H(\\pi(\\cdot \\mid s_t))\\big)\\big]$, where α is a *temperature* "
        "that weighs the entropy (not a step size), so exploration is part of what it "
        "learns rather than noise added from outside (no OU process, no σ to tune; the "
        "authors' later version, Haarnoja et al., 2018b, also tunes α automatically). Its "
        "actor is trained by backpropagating through a sampled action, $a = "
        "\\tanh(\\mu_\\theta(s) + \\sigma_\\theta(s)\\,\\varepsilon)$: the "
        "reparameterisation $a = \\mu + \\sigma\\varepsilon$ of lesson 8's expander, with "
        "σ > 0 learned instead of shrunk to 0. "
        "TD3 and SAC are the usual first choices for continuous control today; DDPG is "
        "where both start, which is why this course teaches it."
    )
experiments_section("ddpg")
checkpoint_panel("ddpg")
