"""Lesson 2: a planner with the true model (MPC) against a model-free learner (DDPG)."""

from functools import partial

import numpy as np
import streamlit as st

from ddpg_core import viz
from ddpg_core.agents import get_algo
from ddpg_core.callbacks import StateRecorder
from ddpg_core.config import ConfigError, field_help
from ddpg_core.course import number
from ddpg_core.evaluation import EVAL_SEED, solve_threshold
from ddpg_core.labs.mpc import (
    EPISODE_STEPS,
    UPRIGHT_RAD,
    UPRIGHT_STEPS,
    Episode,
    MPCConfig,
    MPCPlanner,
    PendulumRun,
    StartsResult,
    evaluate_on_starts,
    pendulum_dynamics,
    plan_episodes,
    seconds_per_action,
)
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import recipe
from ddpg_core.ui import live_trainer, show_source
from ddpg_core.ui.entry import require_app_navigation
from ddpg_core.ui.experiment import experiments_section
from ddpg_core.ui.links import link_choice, link_number, settings_link
from ddpg_core.ui.live import session_owner

require_app_navigation()

ENV_ID = "Pendulum-v1"
MPC_HELP = field_help(MPCConfig)
SWEEP_HORIZONS = (2, 5, 10, 20, 40)
EVAL_STARTS = 5  # DDPG's evaluation below, and the planner's, use the same 5 fixed starts
EVAL_EVERY = 1_000
SOLVED = solve_threshold(ENV_ID)
SOLVED_TEXT = f"{SOLVED:,.0f}".replace("-", "−")  # a true minus sign, as in the text
STEP_BUDGET_S = 1.0  # planning per click here, in the web server (whole episodes: a worker)


def planned(bar, total: int, done: int) -> None:
    """A progress bar for episodes planned in a trainer process."""
    episode = min(done + 1, total)
    bar.progress(done / total, text=f"Planning in a trainer process: episode {episode} of {total}")


def in_trainer(key: str, episodes: int, plan) -> None:
    """``st.session_state[key] = plan(progress=...)``, planned in a trainer process while a
    bar shows how far it is; a failure (a full server, a worker that died) is a message."""
    bar = st.progress(0.0, text="Planning...")
    try:
        st.session_state[key] = plan(progress=partial(planned, bar, episodes))
    except (RuntimeError, TimeoutError) as err:
        st.error(f"The planner could not run: {err}.")
    finally:
        bar.empty()


st.title(f"{number('mb')} · Model-free vs model-based")
st.markdown(
    "Both kinds of agent want the policy with the largest return. They differ in whether "
    "they use a **model** of the environment: a function that predicts the next state and "
    "reward from the current state and action, an estimate of lesson 1's dynamics "
    "$p(s', r \\mid s, a)$."
)
st.latex(
    r"\hat s_{t+1},\ \hat r_{t+1} = f(s_t, a_t) \qquad "
    r"\text{(a deterministic model of } p(s_{t+1}, r_{t+1} \mid s_t, a_t)\text{)}"
)
free, based = st.columns(2)
free.markdown(
    "**Model-free** agents learn a policy or a value function straight from experience, "
    "the steps $(s_t, a_t, r_{t+1}, s_{t+1})$ they collect by trial and error, without "
    "ever predicting what the environment will do. Examples: Q-learning, SARSA, REINFORCE, "
    "and DDPG."
)
based.markdown(
    "**Model-based** agents use a model to look ahead before they act (to *plan*). The "
    "model may be given, as the rules of a board game or the equations of a machine, or "
    "learned from experience. Examples: Dyna-Q (learns a model and practises on it), "
    "Monte Carlo tree search (searches ahead with a simulator), and model predictive "
    "control (MPC)."
)
st.markdown(
    "Below, the same pendulum as in lesson 1 is controlled both ways. The planner gets the "
    "**true** model, the very equations gymnasium simulates, so it needs no experience at "
    "all but must think hard before every action. The learner gets no equations and must "
    "collect experience until it works. Watch what each one spends."
)

# -------------------------------------------------------------------- the planner
st.header("Model-based: plan with the true model (MPC)")
st.markdown(
    "The model is gymnasium's own pendulum physics (g = 10, m = l = 1, Δt = 0.05 s, "
    "|u| ≤ 2, |θ̇| clipped to 8; θ is the angle from upright, wrapped to [−π, π) in the "
    "reward), written for a whole batch of states at once:"
)
st.latex(
    r"\begin{aligned}"
    r"r_{t+1} &= -\left(\theta_t^2 + 0.1\,\dot\theta_t^2 + 0.001\,u_t^2\right) \\"
    r"\dot\theta_{t+1} &= \dot\theta_t + \left(\tfrac{3g}{2l}\sin\theta_t"
    r" + \tfrac{3}{ml^2}u_t\right)\Delta t \\"
    r"\theta_{t+1} &= \theta_t + \dot\theta_{t+1}\,\Delta t"
    r"\end{aligned}"
)
show_source(pendulum_dynamics)
st.markdown(
    "Model predictive control tries many action sequences in the model, H steps ahead, "
    "carries out only the **first** action of the best one, and plans again at the next "
    "step from the state it actually reached:"
)
st.latex(
    r"a_t = \text{first action of } \arg\max_{a_t, \dots, a_{t+H-1}}"
    r" \sum_{k=0}^{H-1} \hat r_{t+k+1}"
)

st.subheader("Planning is the Bellman equation, unrolled")
st.markdown(
    "Lesson 1's Bellman optimality equation says what the best first action is worth: the "
    "next reward plus the discounted value of where it leads. With a deterministic model "
    "there is one next state, so the sum over $p$ disappears, and the equation can be "
    "applied again to $V^*(s_{t+1})$, H times:"
)
st.latex(
    r"V^*(s_t) = \max_{a_t}\left[r_{t+1} + \gamma V^*(s_{t+1})\right]"
    r" = \max_{a_t, \dots, a_{t+H-1}}\Big[\sum_{k=0}^{H-1} \gamma^k r_{t+k+1}"
    r" + \gamma^H V^*(s_{t+H})\Big]"
)
st.markdown(
    "MPC computes this bracket with γ = 1 and **leaves out its last term**: the state "
    "where the plan ends counts as worth nothing. It has no value beyond its horizon, so "
    "whatever pays off only after H steps is invisible to it, however good the model. A "
    "learned value fills exactly that gap: with a good $V$ or $Q$ even a one-step look "
    "ahead is enough, $\\max_a [r + \\gamma V(s')]$. That is why the model-free learners "
    "of lessons 5, 6, 8 and 9 learn values, and why DDPG's critic is trained toward "
    "$r + \\gamma (1 - d)\\, Q(s', \\mu(s'))$ (lessons 6 and 9 replace Q and μ there "
    "by slowly moving copies). The horizon sweep below and the "
    "guided experiments at the end of the lesson show what a short horizon costs."
)

st.subheader("Two ways to search")
st.markdown(
    "- **Random shooting**: N sequences drawn uniformly from $[-2, 2]^H$; keep the best.\n"
    "- **CEM** (cross-entropy method): draw N sequences from a Gaussian $\\mathcal{N}(\\mu, "
    "\\sigma^2)$, refit $\\mu, \\sigma$ to the best ones (the elites), repeat; act on $\\mu$. "
    "Each step starts from the last plan shifted by one step. Here μ and σ are the search "
    "distribution's mean and spread, not a policy."
)
with st.expander("The code of both searches"):
    show_source(MPCPlanner._random_shooting)
    show_source(MPCPlanner._cem)
st.latex(
    r"\text{cost per action} = N \times H \ \text{(random shooting)}, \qquad"
    r" \text{iterations} \times N \times H + H \ \text{(CEM: the last } H"
    r" \text{ score its final plan)} \ \text{model evaluations}"
)

method_col, h_col, n_col, it_col, el_col = st.columns(5)
link_choice("method", "mb.method", ["random", "cem"])
link_number("horizon", "mb.h", 1, 60, 20)
link_number("samples", "mb.n", 10, 1000, 200)
link_number("iterations", "mb.iter", 1, 5, 3)
link_number("elite_frac", "mb.elite", 0.05, 0.5, 0.1)
method = method_col.radio(
    "Search",
    ["random", "cem"],
    key="mb.method",
    help=MPC_HELP["method"],
    format_func={"random": "random shooting", "cem": "CEM"}.get,
)
horizon = h_col.slider("Horizon H (steps)", 1, 60, 20, key="mb.h", help=MPC_HELP["horizon"])
samples = n_col.slider("Samples N", 10, 1000, 200, 10, key="mb.n", help=MPC_HELP["samples"])
iterations = it_col.slider(
    "CEM iterations", 1, 5, 3, key="mb.iter", help=MPC_HELP["iterations"], disabled=method != "cem"
)
elite_frac = el_col.slider(
    "Elite fraction",
    0.05,
    0.5,
    0.1,
    0.05,
    key="mb.elite",
    help=MPC_HELP["elite_frac"],
    disabled=method != "cem",
)
settings_link()
try:
    mpc_config = MPCConfig(method, horizon, samples, iterations, elite_frac)
except ConfigError as err:
    st.error(f"The planner cannot use these settings: {err}")
    st.stop()


def new_mpc_run() -> None:
    seed = st.session_state["mb.seed"] = st.session_state.get("mb.seed", -1) + 1
    st.session_state["mb.run"] = PendulumRun(seed=seed, planner=MPCPlanner(mpc_config, seed=seed))


if "mb.run" not in st.session_state:
    new_mpc_run()
mpc: PendulumRun = st.session_state["mb.run"]
mpc.planner.configure(mpc_config)

b1, b2, b3, b4 = st.columns(4)
b1.button(
    "Plan + act 1 step",
    key="mb.step",
    on_click=mpc.run,
    args=(1,),
    disabled=mpc.done,
    type="primary",
    help="Plan from the current state, then apply the first planned torque.",
)
b2.button(
    "20 steps", key="mb.step20", on_click=mpc.run, args=(20,), kwargs={"budget_s": STEP_BUDGET_S},
    disabled=mpc.done,
    help=f"20 steps, or as many as {STEP_BUDGET_S:g} s of planning allows (then press again).",
)  # fmt: skip
b3.button(
    "Rest of the episode",
    key="mb.finish",
    on_click=mpc.run,
    args=(EPISODE_STEPS,),
    kwargs={"budget_s": STEP_BUDGET_S},
    disabled=mpc.done,
    help=f"Runs to step 200, or for {STEP_BUDGET_S:g} s if planning is slow (then press again).",
)
b4.button("Reset", key="mb.reset", on_click=new_mpc_run, help="A new episode from a new start.")

scene_col, cost_col = st.columns([3, 2])
with cost_col:
    plan = mpc.last_plan
    st.metric("Step t", f"{mpc.steps} / {EPISODE_STEPS}")
    st.metric("Return so far", f"{mpc.episode_return:.1f}")
    st.metric(
        "Model evaluations for the last action", "—" if plan is None else f"{plan.model_evals:,}"
    )
    st.metric(
        "Planning time per action", "—" if plan is None else f"{mpc.plan_ms_per_action:.1f} ms"
    )
    st.metric("Model evaluations this episode", f"{mpc.model_evals:,}")
    st.metric("Experience used to learn", "0 samples", help="The planner never learns.")
with scene_col:
    figure = viz.scene_figure(ENV_ID, mpc.state, "The pendulum and the planned path")
    if plan is not None:
        figure = viz.with_planned_path(figure, mpc.states[-2], plan.sequence)
    st.plotly_chart(figure, key="mb.scene")
    if plan is not None:
        st.caption(
            f"Dotted: where the model says the tip goes if all H = {len(plan.sequence)} planned "
            f"torques were applied (predicted return {plan.predicted_return:.1f}). Only the "
            "first is; then it plans again."
        )
if mpc.done:
    st.success(
        f"Episode over: return {mpc.episode_return:.1f} from this one start. One episode is "
        f"not yet a verdict: below, the planner plays the {EVAL_STARTS} fixed evaluation "
        "starts that DDPG is judged on."
    )
st.plotly_chart(viz.pendulum_trace_chart(mpc.records), key="mb.trace")

with st.expander("How far must the planner look ahead?"):
    st.markdown(
        f"One full episode for each horizon H in {', '.join(map(str, SWEEP_HORIZONS))}, all "
        "from the same start (`reset(seed=0)`), with the search and N chosen above. "
        f"*Held upright*: |θ| < {UPRIGHT_RAD} rad over the last {UPRIGHT_STEPS} steps. "
        "Predict first: from which H on does the planner get the pendulum up?"
    )
    if st.button("Run the horizons", key="mb.sweep"):
        episodes = [Episode(MPCConfig(method, h, samples, iterations, elite_frac))
                    for h in SWEEP_HORIZONS]  # fmt: skip
        plan = partial(plan_episodes, episodes, in_pool=True, owner=session_owner())
        in_trainer("mb.sweep_rows", len(episodes), plan)
    if "mb.sweep_rows" in st.session_state:
        st.dataframe(
            [
                {
                    "horizon H": r.config.horizon,
                    "return": round(r.episode_return, 1),
                    "held upright": "yes" if r.upright else "no",
                    "model evaluations per action": round(r.evals_per_action),
                    "ms per action": round(1000 * r.seconds_per_action, 2),
                }
                for r in st.session_state["mb.sweep_rows"]
            ],
            hide_index=True,
        )

st.subheader("Score the planner as DDPG is scored")
st.markdown(
    f"A fair comparison needs the same test. DDPG's evaluation below plays one greedy "
    f"episode from each of {EVAL_STARTS} fixed starts, `reset(seed={EVAL_SEED} + i)`, and "
    f"reports their mean return; in this course a run is *solved* when that mean reaches "
    f"{SOLVED_TEXT}. This button plays the planner, with the settings above, from the same "
    f"{EVAL_STARTS} starts."
)


def evaluate_mpc() -> None:
    plan = partial(evaluate_on_starts, mpc_config, EVAL_STARTS, in_pool=True, owner=session_owner())
    in_trainer("mb.eval", EVAL_STARTS, plan)


if st.button(
    "Evaluate the planner on the 5 starts",
    key="mb.evaluate",
    icon=":material/rule:",
    help="Five full episodes of planning, in one of the server's trainer processes (taking "
    "turns with the class's agents): a few seconds with the default settings.",
):
    evaluate_mpc()
mpc_eval: StartsResult | None = st.session_state.get("mb.eval")
if mpc_eval is not None and mpc_eval.config != mpc_config:
    st.caption("The settings changed since this evaluation: press the button again to update.")
if mpc_eval is not None:
    st.dataframe(
        [
            {
                "start": f"{i + 1}: θ = {np.degrees(theta):.0f}°, θ̇ = {thetadot:.2f}",
                "return": round(episode.episode_return, 1),
                "held upright": "yes" if episode.upright else "no",
            }
            for i, ((theta, thetadot), episode) in enumerate(
                zip(mpc_eval.starts, mpc_eval.episodes, strict=True)
            )
        ],
        hide_index=True,
    )
    verdict = "solved" if mpc_eval.mean_return >= SOLVED else "not solved"
    st.markdown(
        f"Mean return over the {EVAL_STARTS} starts: **{mpc_eval.mean_return:,.1f}** "
        f"({verdict}, by this course's {SOLVED_TEXT})."
    )

# ----------------------------------------------------------------------- the learner
ddpg_config = get_algo("ddpg").config("fast")
n_updates = ddpg_config.updates_per_step
UPDATES = "one gradient update" if n_updates == 1 else f"{n_updates} gradient updates"
st.header("Model-free: learn from experience (DDPG)")
st.markdown(
    "The panel below is DDPG, the algorithm this course builds up to. For now treat it as "
    "a **black box** that learns from experience only; lessons 3 to 9 open it one piece "
    "at a time: the Bellman equations solved with a model (3, dynamic programming) and "
    "learned from samples (4, Monte Carlo and TD), a value $Q(s, a)$ learned from the "
    "Bellman equation (5, Q-learning), a "
    "neural network for Q with a replay buffer and a target network (6, DQN), the "
    "policy gradient (7), an actor $\\mu(s)$ for continuous actions (8, DPG), and all of "
    "it together (9, DDPG)."
)
st.markdown(
    f"What it does, in short: it never sees the equations. Its first "
    f"{ddpg_config.learning_starts:,} steps are uniformly random actions that fill its "
    f"replay buffer with steps $(s_t, a_t, r_{{t+1}}, s_{{t+1}})$. From then on it acts "
    f"with exploration noise, stores every step, and after each one makes "
    f"{UPDATES} of a critic $Q(s, a)$ and an actor $\\mu(s)$ on a random minibatch of "
    f"{ddpg_config.batch_size} stored steps. It runs with the *fast* preset (small "
    f"networks). Every {EVAL_EVERY:,} steps it is evaluated on the "
    f"{EVAL_STARTS} fixed starts; the dashed line marks {SOLVED_TEXT}, solved. Press "
    f"**Train** and watch the red line."
)


build_ddpg = recipe(
    "ddpg", ENV_ID, eval_every=EVAL_EVERY, eval_episodes=EVAL_STARTS, callbacks=(StateRecorder,)
)


def render_ddpg(trainer: TrainerView) -> None:
    c1, c2, c3 = st.columns(3)
    c1.metric(
        "Gradient updates",
        f"{trainer.updates:,}",
        help=f"Each: one critic and one actor step on a minibatch of "
        f"{trainer.config.batch_size} transitions.",
    )
    c2.metric("Training time", f"{trainer.elapsed_s():.1f} s")
    act_ms = 1000 * seconds_per_action(lambda o: trainer.agent.act(o, explore=False), trainer.obs)
    c3.metric("Time per action", f"{act_ms:.2f} ms", help="One forward pass of the actor μ(s).")
    st.plotly_chart(viz.returns_chart(trainer.history, SOLVED), key="mb.returns")
    st.plotly_chart(
        viz.episode_animation(
            ENV_ID, trainer.callback(StateRecorder).last_episode_states, "Last training episode"
        ),
        key="mb.episode",
    )
    cost_table(trainer, act_ms)


def cost_table(trainer: TrainerView, act_ms: float) -> None:
    st.subheader("What each one spends")
    evals = trainer.history.evals
    planned: StartsResult | None = st.session_state.get("mb.eval")
    if planned is not None and planned.config != mpc_config:
        planned = None  # evaluated with other settings: not the planner shown above
    plan = mpc.last_plan
    if planned is not None:
        mpc_work = f"{planned.evals_per_action:,.0f} model evaluations"
        mpc_ms = f"{1000 * planned.seconds_per_action:.1f} ms"
    else:
        mpc_work = "—" if plan is None else f"{plan.model_evals:,} model evaluations"
        mpc_ms = "—" if plan is None else f"{mpc.plan_ms_per_action:.1f} ms"
    mpc_mean = "press “Evaluate the planner”" if planned is None else f"{planned.mean_return:.1f}"
    ddpg_mean = (
        f"{evals[-1]['return_mean']:.1f} (at step {evals[-1]['step']:,})"
        if evals
        else "not evaluated yet"
    )

    def solved(mean: float | None) -> str:
        return "—" if mean is None else ("yes" if mean >= SOLVED else "no")

    st.table(
        {
            "": [
                "needs a model",
                "experience (env steps) to learn",
                "gradient updates",
                "work per action",
                "time per action",
                f"mean return over the {EVAL_STARTS} evaluation starts",
                f"solved (mean ≥ {SOLVED_TEXT})",
            ],
            "MPC (true model)": [
                "yes, an exact one",
                "0",
                "0",
                mpc_work,
                mpc_ms,
                mpc_mean,
                solved(None if planned is None else planned.mean_return),
            ],
            "DDPG (model-free)": [
                "no",
                f"{trainer.steps:,}",
                f"{trainer.updates:,}",
                "one actor forward pass",
                f"{act_ms:.2f} ms",
                ddpg_mean,
                solved(evals[-1]["return_mean"] if evals else None),
            ],
        }
    )
    st.caption(
        "Both returns are means over the same fixed starts, `reset(seed="
        f"{EVAL_SEED} + i)`, i < {EVAL_STARTS}: the planner's from the button above, "
        "DDPG's from its latest evaluation (greedy: no exploration noise)."
    )


live_trainer("mb.ddpg", build_ddpg, ddpg_config, render_ddpg, settings={"environment": ENV_ID})

st.markdown(
    "**The trade.** The planner is competent at once, but only because it was handed a "
    "perfect model, and it pays at every single step: thousands of model evaluations per "
    "action, for as long as it runs. The learner needs no model, but pays up front: "
    "thousands of environment steps and gradient updates before it balances. Once trained, "
    "each action costs one small network evaluation. Exact models are rare outside games "
    "and simulators; learned models are imperfect, and a planner will happily exploit their "
    "errors. That is why model-free methods such as DDPG, the subject of this course, are "
    "popular for continuous control, and why many modern methods mix both ideas."
)

experiments_section("mb")
