"""AppTest runs of lessons 1, 2 and 11: each renders, and its main interactions do what they say."""

from pathlib import Path

import numpy as np
import pytest
from streamlit.testing.v1 import AppTest

from ddpg_core.agents import get_algo
from ddpg_core.envs.mujoco_render import is_blank, shared_frames
from ddpg_core.labs.mpc import PendulumRun
from ddpg_core.trainer import Trainer
from tests.apptest import metrics, ok

PAGES = Path(__file__).resolve().parent.parent / "pages"


def _open(name: str) -> AppTest:
    at = AppTest.from_file(str(PAGES / name), default_timeout=60).run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    return at


@pytest.fixture(scope="module")
def lesson1() -> AppTest:
    return _open("1_reinforcement_learning.py")


@pytest.fixture(scope="module")
def lesson2() -> AppTest:
    return _open("2_model_free_vs_model_based.py")


# ----------------------------------------------------------------------------- lesson 1
def test_lesson1_shows_the_loop_and_its_equations(lesson1):
    assert lesson1.title[0].value.startswith("1 · Reinforcement learning")
    assert len(lesson1.latex) >= 4
    assert lesson1.get("graphviz_chart")
    assert metrics(lesson1)["Last reward r"] == "—"


def test_lesson1_torque_slider_drives_the_pendulum(lesson1):
    replica = PendulumRun(seed=0)  # the page's first episode starts from seed 0
    lesson1.slider(key="rl.torque").set_value(2.0).run()
    ok(lesson1.button(key="rl.step").click().run())
    first = replica.step(2.0)
    assert metrics(lesson1)["Step t"] == "1 / 200"
    assert metrics(lesson1)["Last reward r"] == f"{first.reward:.2f}"
    lesson1.slider(key="rl.torque").set_value(-2.0).run()
    ok(lesson1.button(key="rl.step10").click().run())
    replica.run(10, torque=-2.0)
    assert metrics(lesson1)["Step t"] == "11 / 200"
    assert metrics(lesson1)["Last reward r"] == f"{replica.records[-1].reward:.2f}"
    ok(lesson1.button(key="rl.reset").click().run())
    assert metrics(lesson1)["Step t"] == "0 / 200"


def test_lesson1_pulls_update_the_estimates(lesson1):
    lab = lesson1.session_state["rl.bandit"]
    assert lab.counts.sum() == 0
    ok(lesson1.button(key="rl.pull_2").click().run())
    lab = lesson1.session_state["rl.bandit"]
    assert lab.counts.tolist() == [0, 0, 1, 0, 0]
    assert lab.estimates[2] == pytest.approx(lab.pulls[-1].reward)
    assert "**arm 3** (your choice)" in " ".join(m.value for m in lesson1.markdown)
    ok(lesson1.button(key="rl.auto100").click().run())
    assert lesson1.session_state["rl.bandit"].counts.sum() == 101
    assert lesson1.get("plotly_chart")  # estimates and curves


def test_lesson1_epsilon_applies_and_k_makes_a_new_bandit(lesson1):
    lesson1.slider(key="rl.eps").set_value(1.0).run()
    assert lesson1.session_state["rl.bandit"].agent.epsilon == 1.0
    ok(lesson1.slider(key="rl.k").set_value(3).run())
    assert "new bandit" in lesson1.info[0].value
    assert lesson1.session_state["rl.bandit"].counts.tolist() == [0, 0, 0]
    assert len([b for b in lesson1.button if b.key.startswith("rl.pull_")]) == 3


def test_lesson1_step_size_applies_without_a_new_bandit(lesson1):
    ok(lesson1.button(key="rl.pull_0").click().run())
    pulls = len(lesson1.session_state["rl.bandit"].pulls)
    lesson1.select_slider(key="rl.alpha").set_value("α = 0.1").run()
    lab = lesson1.session_state["rl.bandit"]
    assert lab.agent.step_size == 0.1 and len(lab.pulls) == pulls  # the same run goes on
    lesson1.select_slider(key="rl.alpha").set_value("1/n").run()
    assert lesson1.session_state["rl.bandit"].agent.step_size is None


def test_lesson1_compares_epsilons(lesson1):
    ok(lesson1.button(key="rl.compare").click().run())
    curves = lesson1.session_state["rl.comparison"]
    assert 0.0 in curves.epsilons and curves.average_reward.shape[1] == 1000


# ----------------------------------------------------------------------------- lesson 2
def test_lesson2_mpc_step_plans_and_counts_its_cost(lesson2):
    assert metrics(lesson2)["Step t"] == "0 / 200"
    ok(lesson2.button(key="mb.step").click().run())
    shown = metrics(lesson2)
    assert shown["Step t"] == "1 / 200"
    assert shown["Model evaluations for the last action"] == "4,000"  # N x H = 200 x 20
    assert shown["Planning time per action"].endswith(" ms")
    lesson2.radio(key="mb.method").set_value("cem").run()
    ok(lesson2.button(key="mb.step20").click().run())
    shown = metrics(lesson2)
    assert shown["Step t"] == "21 / 200"
    assert shown["Model evaluations for the last action"] == "12,020"  # 3 rounds + the mean


def test_lesson2_settings_reach_the_planner(lesson2):
    lesson2.slider(key="mb.h").set_value(5).run()
    lesson2.slider(key="mb.n").set_value(50).run()
    ok(lesson2.button(key="mb.step").click().run())
    assert metrics(lesson2)["Model evaluations for the last action"] == f"{50 * 5 * 3 + 5:,}"


def test_lesson2_horizon_sweep(lesson2):
    lesson2.radio(key="mb.method").set_value("random").run()
    ok(lesson2.button(key="mb.sweep").click().run())
    table = lesson2.dataframe[0].value
    assert list(table["horizon H"]) == [2, 5, 10, 20, 40]
    assert table["return"].iloc[0] < table["return"].iloc[-1]


def test_lesson2_evaluates_the_planner_on_ddpgs_evaluation_starts(lesson2):
    lesson2.radio(key="mb.method").set_value("random").run()
    lesson2.slider(key="mb.h").set_value(20).run()
    lesson2.slider(key="mb.n").set_value(200).run()
    ok(lesson2.button(key="mb.evaluate").click().run())
    result = lesson2.session_state["mb.eval"]
    assert len(result.episodes) == 5 and result.config.horizon == 20
    assert f"**{result.mean_return:,.1f}**" in " ".join(m.value for m in lesson2.markdown)
    ok(lesson2.button(key="mb.ddpg.step").click().run())  # draws the cost table
    costs = lesson2.table[0].value
    assert f"{result.mean_return:.1f}" in costs["MPC (true model)"].tolist()


def test_lesson2_ddpg_step_counts_samples(lesson2):
    before = int(metrics(lesson2).get("Env steps", "0").replace(",", ""))
    ok(lesson2.button(key="mb.ddpg.step").click().run())
    shown = metrics(lesson2)
    steps = before + 200
    assert shown["Env steps"] == f"{steps:,}"
    warmup = get_algo("ddpg").config("fast").learning_starts
    assert steps < warmup and shown["Gradient updates"] == "0"  # random steps come first
    text = " ".join(m.value for m in lesson2.markdown)
    assert f"first {warmup:,} steps are uniformly random" in text
    costs = lesson2.table[0].value
    assert f"{steps:,}" in costs["DDPG (model-free)"].tolist()


# ----------------------------------------------------------------------------- lesson 11
def test_lesson7_renders_mujoco_and_trains():
    at = _open("11_applications.py")
    assert len(at.get("flex_container")) > 8  # the application cards
    assert at.selectbox(key="apps.env").value == "InvertedPendulum-v5"
    frame = at.get("image")[0]
    assert frame is not None
    ok(at.button(key="apps.ddpg.step").click().run())
    assert metrics(at)["Env steps"] == "200"
    ok(at.button(key="apps.watch").click().run())
    gif = at.session_state["apps.gif"]
    assert gif[0] == "InvertedPendulum-v5" and gif[1][:6] == b"GIF89a"
    ok(at.selectbox(key="apps.env").set_value("Reacher-v5").run())
    assert "step 0" in at.info[0].value  # the live trainer says it restarted
    assert metrics(at)["Env steps"] == "0"
    assert not is_blank(shared_frames("Reacher-v5").frame(np.zeros(4)))


def test_lesson7_trains_td3_beside_ddpg_on_the_same_task():
    at = _open("11_applications.py")
    assert at.radio(key="apps.learner").value == "ddpg"
    ok(at.button(key="apps.ddpg.step").click().run())
    ok(at.radio(key="apps.learner").set_value("td3").run())
    assert "learner" in at.info[0].value and "step 0" in at.info[0].value  # a new agent
    ok(at.button(key="apps.ddpg.step").click().run())
    trainer = at.session_state["live_trainer.apps.ddpg"].view
    assert trainer.algo.name == "td3" and trainer.steps == 200
    assert trainer.config == get_algo("td3").config("fast")


def test_lesson7_trainer_evaluates_on_mujoco_observations():
    """MuJoCo observations are float64; the greedy evaluation (every 2000 steps) must take them."""
    trainer = Trainer(
        "ddpg", get_algo("ddpg").config("fast"), "InvertedPendulum-v5", eval_episodes=1
    )
    row = trainer.evaluate()
    assert np.isfinite(row["return_mean"]) and np.isfinite(row["q_pred"])
