"""Lesson 11: where DDPG is used, honestly, and DDPG learning a MuJoCo robot live."""

import streamlit as st

from ddpg_core import results, viz
from ddpg_core.agents import get_algo
from ddpg_core.course import number
from ddpg_core.envs import physical_state
from ddpg_core.envs.mujoco_render import MUJOCO_IDS, MujocoFrames, RenderError, shared_frames
from ddpg_core.evaluation import solve_threshold
from ddpg_core.labs.rollout import record_episode
from ddpg_core.results.inverted_pendulum import critic_sentence, learning_sentence, td3_sentence
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import recipe
from ddpg_core.ui import live_run, live_trainer
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.links import link_choice, settings_link

require_app_navigation()

KEY = "apps.ddpg"
LEARNERS = ("ddpg", "td3")  # TD3: ddpg_core/agents/td3.py, the end of this page
APPLICATIONS = (
    (
        "Robotics control",
        "Joint torques and gripper forces are continuous, which is what DDPG was made for. "
        "The paper's own tests were simulated robots: reaching, grasping, walking, some "
        "learned straight from camera pixels.",
        "Trial and error on a real robot is slow, wears it out and can be dangerous, so "
        "policies are mostly trained in simulation and then transferred. DDPG is sensitive "
        "to its settings; its successors TD3 and SAC are the usual choice today.",
    ),
    (
        "Autonomous vehicles",
        "Steering, throttle and braking are continuous. DDPG has been used for lane keeping "
        "in simulators, and once to teach a real car to follow a lane from its camera in a "
        "day of driving (Kendall et al., 2018).",
        "Those are research demonstrations. Production self-driving relies mostly on "
        "supervised learning, classical planning and control, because safety needs "
        "guarantees that trial and error cannot give.",
    ),
    (
        "Finance",
        "How much of each asset to hold is a continuous action, and many papers train DDPG "
        "on historical prices for trading or portfolio allocation.",
        "Backtests overfit easily, markets change, and real trades move prices. Treat "
        "reported profits with caution: there is little public evidence of such agents "
        "managing real money well.",
    ),
    (
        "Healthcare",
        "Doses and device settings (drugs, insulin, ventilators) are continuous, and "
        "researchers study RL treatment policies learned from hospital records.",
        "Nobody may learn by trial and error on patients, so this work is offline and "
        "retrospective, and judging a policy without trying it is hard. Medical image "
        "analysis, sometimes listed here, is almost entirely supervised learning, not RL.",
    ),
    (
        "Game playing",
        "Games with continuous controls (steering, aiming, physics-based characters) fit "
        "DDPG: the paper itself learned to drive in the TORCS racing game from pixels.",
        "Board games have discrete moves; there the tools are search with value networks "
        "(AlphaZero) or DQN-style methods, not DDPG.",
    ),
    (
        "Resource management",
        "Energy systems (heating and cooling set-points), networks and data centres have "
        "continuous knobs, and DDPG appears in research on them.",
        "Deployed systems mostly use model predictive control or simple rules, which are "
        "easier to check: the planner of lesson 2, not a model-free learner.",
    ),
    (
        "Virtual simulations",
        "Simulators are where DDPG is most at home: trials are free, fast and safe. Physics "
        "engines such as MuJoCo, used below and in the paper, are the standard test bed.",
        "What a policy learns in simulation may fail on the real thing (the sim-to-real "
        "gap); randomising the simulator's physics during training helps.",
    ),
    (
        "Industrial control",
        "Temperatures, flows, pressures and robot arms on a production line are continuous "
        "control problems, and RL is being tried on them.",
        "Industry runs overwhelmingly on PID controllers and MPC, which are predictable "
        "and certifiable. Predictive maintenance, sometimes listed here, is a prediction "
        "(supervised) problem rather than control.",
    ),
)
TARGETS = {  # each learner's critic target and target update
    "ddpg": r"y_i = r_i + \gamma\,(1 - d_i)\,Q'\!\left(s_{i+1}, \mu'(s_{i+1})\right), \qquad"
    r"\theta' \leftarrow \tau\,\theta + (1 - \tau)\,\theta'",
    "td3": r"\begin{gathered} y_i = r_i + \gamma\,(1 - d_i) \min_{j=1,2} Q'_j\!\left(s_{i+1},"
    r"\tilde a_{i+1}\right), \\ \tilde a_{i+1} = \mu'(s_{i+1})"
    r"+ \operatorname{clip}(\varepsilon, -c, c), \\ \theta' \leftarrow \tau\,\theta"
    r"+ (1 - \tau)\,\theta' \text{ every } d \text{ critic updates} \end{gathered}",
}
REWARD_MAX = {  # the largest reward one step can give
    "InvertedPendulum-v5": 1.0,  # +1 while the pole is up
    "InvertedDoublePendulum-v5": 10.0,  # the alive bonus, minus penalties >= 0
    "Reacher-v5": 0.0,  # minus a distance, minus a torque cost
}
TASKS = {
    "InvertedPendulum-v5": (
        "A cart on a rail with a pole on a hinge. Observation: cart position, pole angle and "
        "their velocities (4 numbers). Action: the force on the cart, in [−3, 3]. Reward: +1 "
        "for every step the pole stays within 0.2 rad of upright; the episode ends when it "
        "falls, or after 1,000 steps, so 1,000 is the best return. "
        f"{learning_sentence(results.load('inverted_pendulum'))} The end of the page looks at "
        "why."
    ),
    "InvertedDoublePendulum-v5": (
        "Two poles stacked on a cart (9 observations, 1 action in [−1, 1]). Reward: 10 per "
        "step alive minus penalties for the tip's distance from the top and for speed; up to "
        "1,000 steps. Much harder: expect many minutes of training."
    ),
    "Reacher-v5": (
        "A two-joint arm on a table must touch a target placed at random (10 observations, "
        "2 joint torques in [−1, 1]). Reward: minus the fingertip's distance to the target, "
        "minus a small cost for torque, for 50 steps; good returns are around −4."
    ),
}

st.title(f"{number('apps')} · Applications")
st.markdown(
    "DDPG's gift is **continuous actions**: a torque, a steering angle, a dose, picked from "
    "a range instead of a short list, by an actor network $\\mu(s)$ in one forward pass. "
    "Its price is **many trials**: it learns by trial and error, usually hundreds of "
    "thousands of steps on real tasks. That combination decides where it is used: where "
    "actions are continuous and trials are cheap, which mostly means simulators."
)

st.header("Where DDPG is used, and what to make of it")
columns = st.columns(2)
for i, (area, use, caveat) in enumerate(APPLICATIONS):
    with columns[i % 2].container(border=True):
        st.markdown(f"**{i + 1}. {area}**  \n{use}")
        st.caption(f"Honestly: {caveat}")

st.header("The paper's test bed: a MuJoCo robot, learning live")
st.markdown(
    "Lillicrap et al. tested DDPG on more than 20 simulated physics tasks in the MuJoCo "
    "engine, with the same algorithm and settings for all. Here the same DDPG as in the "
    "previous lessons (*fast* preset) learns one of them, or TD3, DDPG with the three "
    "changes explained at the end of this page, with the same preset; the pictures come "
    "from MuJoCo's own renderer."
)
link_choice("env", "apps.env", MUJOCO_IDS)
link_choice("learner", "apps.learner", LEARNERS)
task_column, learner_column = st.columns([3, 2])
env_id = task_column.selectbox(
    "Task",
    MUJOCO_IDS,
    key="apps.env",
    help="Changing the task starts a new agent: the networks' sizes depend on the task.",
)
algo = learner_column.radio(
    "Learner",
    LEARNERS,
    key="apps.learner",
    format_func=lambda name: get_algo(name).title,
    horizontal=True,
    help="TD3 is DDPG with three changes, explained at the end of this page. Changing the "
    "learner starts a new agent, with the same fast preset.",
)
settings_link()
st.latex(TARGETS[algo])
st.markdown(TASKS[env_id])


def frames() -> MujocoFrames:
    """The renderer for the chosen task, shared by every session (it only draws poses)."""
    return shared_frames(env_id)


def show_frame(trainer: TrainerView) -> None:
    try:
        image = frames().frame(physical_state(trainer.env))
    except RenderError as err:
        st.warning(str(err))
        return
    st.image(image, caption="The robot now, as it trains (exploration noise on)")


build = recipe(algo, env_id, eval_every=2000, eval_episodes=3)


TD3_CRITIC = (
    " TD3 has two critics; blue is the first, Q₁, the one its actor climbs. Both regress on "
    "a target that takes the smaller of the two target critics."
)


def value_ceiling(config) -> float:
    """No state is worth more than the largest reward per step, forever: r_max / (1 - γ)."""
    return REWARD_MAX[env_id] / (1 - config.gamma)


def render(trainer: TrainerView) -> None:
    picture, chart = st.columns([2, 3])
    with picture:
        show_frame(trainer)
    with chart:
        threshold = solve_threshold(env_id)
        st.plotly_chart(viz.returns_chart(trainer.history, threshold), key="apps.returns")
    ceiling = value_ceiling(trainer.config)
    critic = viz.q_vs_mc_chart(trainer.history).add_hline(
        y=ceiling, line_dash="dash", annotation_text=f"ceiling r_max / (1 − γ) = {ceiling:g}"
    )
    st.plotly_chart(critic, key="apps.q_vs_mc")
    st.caption(
        "Blue: the critic's Q(s, a) averaged over the states of the greedy evaluation episodes. "
        "Orange: the discounted return those episodes actually collected; where the time limit "
        "cut an episode it adds γ^(T−t) Q(s_T, μ(s_T)), as the critic's own target does (so an "
        "overestimating critic lifts orange a little too). Dashed: no state can be worth more "
        f"than the largest reward per step forever, {REWARD_MAX[env_id]:g} / (1 − γ). Blue above "
        "orange, or above the dashed line, is overestimation."
        + TD3_CRITIC
        * (trainer.algo.name == "td3")
    )


live_trainer(
    KEY,
    build,
    get_algo(algo).config("fast"),
    render,
    settings={"environment": env_id, "learner": get_algo(algo).title},
)

st.subheader("Watch the current policy")
st.markdown(
    "One episode with the actor as it is now, without exploration noise, replayed in "
    "MuJoCo frames (the first 12 seconds at most). Press it before training and again "
    "after: the difference is what DDPG has learned."
)


def play_episode(trainer: TrainerView) -> None:
    """Record one greedy episode and keep it as an animated GIF of MuJoCo frames."""
    agent = trainer.agent
    try:
        episode = record_episode(env_id, lambda obs: agent.act(obs, explore=False), seed=7)
        st.session_state["apps.gif"] = (env_id, frames().gif(episode.states), episode.total)
    except RenderError as err:
        st.warning(str(err))
    except Exception as err:  # the page boundary: a message, never a traceback
        st.error(f"Could not play an episode: {err}")


run = live_run(KEY)
if st.button("Play one episode", key="apps.watch", icon=":material/movie:") and run and run.view:
    with st.spinner("Running the episode and rendering the frames..."), run.turn():
        play_episode(run.view)  # the page's view: the weights as of this moment
if st.session_state.get("apps.gif", (None,))[0] == env_id:
    _, gif, total = st.session_state["apps.gif"]
    st.image(gif, caption=f"Return of this episode: {total:.1f}")

st.header("Learn, lose, regain: overestimation, and what TD3 changes")
GAMMA = get_algo("ddpg").config("fast").gamma
CEILING = 1 / (1 - GAMMA)  # r_max / (1 - γ) with r_max = 1
st.markdown(
    "On InvertedPendulum every reward is at most 1, so no state is worth more than "
    f"$1 + \\gamma + \\gamma^2 + \\dots = 1/(1-\\gamma) = {CEILING:.0f}$ with the fast "
    f"preset's γ = {GAMMA:g} (the dashed line on the critic's chart above). The critic is not "
    "told this."
)
st.markdown(
    f"{critic_sentence(results.load('inverted_pendulum'), CEILING)} A critic above the ceiling "
    "**overestimates**: no state is worth that much. That is what Fujimoto et al. (2018) "
    "describe."
)
st.markdown(
    "Why would the critic overestimate? The actor climbs the critic's slope, so it is drawn "
    "to actions where the critic's errors happen to be positive, and the target "
    "$y = r + \\gamma Q'(s', \\mu'(s'))$ copies those errors into the values of other "
    "states. Maximising over noisy estimates is biased upward, like the max in Q-learning "
    "(lesson 6), where it is known to lead to poor policies. Fujimoto et al. showed that the "
    "bias persists in actor-critic methods such as DDPG, and measured it on MuJoCo tasks."
)
st.markdown(
    "**TD3** (Twin Delayed DDPG, Fujimoto et al., 2018) keeps DDPG and changes three things, "
    "each aimed at that failure:\n"
    "1. **Clipped double Q-learning.** Two critics; the target takes the smaller, "
    "$y = r + \\gamma\\,(1-d) \\min_{j=1,2} Q'_j(s', \\tilde a)$. An error must fool "
    "both critics to raise the target.\n"
    "2. **Delayed policy updates.** The actor and the target networks are updated once for "
    "every two critic updates, so the actor climbs a critic whose errors have had time to "
    "shrink.\n"
    "3. **Target policy smoothing.** The target's action gets clipped noise, "
    "$\\tilde a = \\mu'(s') + \\operatorname{clip}(\\varepsilon, -c, c)$ with "
    "$\\varepsilon \\sim \\mathcal N(0, \\tilde\\sigma^2)$ (the paper: "
    "$\\tilde\\sigma = 0.2$, $c = 0.5$): the target averages Q over nearby actions, so "
    "a narrow spike in the critic cannot be exploited.\n\n"
    "In their experiments TD3 matched or outperformed DDPG and the other methods they "
    "compared on the MuJoCo tasks they tried."
)
st.markdown(
    "Pick **TD3** under *Learner* above and train again. "
    f"{td3_sentence(results.load('inverted_pendulum'))} The smaller of two estimates errs "
    "low rather than high. The other "
    "lessons teach DDPG itself; TD3 is written as DDPG with these three changes, each named "
    "where it happens (`ddpg_core/agents/td3.py`)."
)
