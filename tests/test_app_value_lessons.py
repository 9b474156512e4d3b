"""AppTest runs of lessons 5 (Q-learning), 4 (DQN) and 5 (DPG): each renders, trains on Step,
takes live knobs without a restart, and rebuilds (saying so) on a structural one."""

from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from tests.apptest import metrics, ok

PAGES = Path(__file__).resolve().parent.parent / "pages"


def _open(name: str) -> AppTest:
    return ok(AppTest.from_file(str(PAGES / name), default_timeout=60).run())


def _run(at: AppTest, key: str):
    """The page's LiveRun (the live trainer's state in this session)."""
    return at.session_state[f"live_trainer.{key}"]


def _step(at: AppTest, key: str) -> AppTest:
    return ok(at.button(key=f"{key}.step").click().run())


def _restarted(at: AppTest) -> bool:
    """Whether the page said that a knob change rebuilt the agent."""
    return any("starts again from step 0" in i.value for i in at.info)


# ------------------------------------------------------------------------- lesson 5
@pytest.fixture(scope="module")
def lesson3() -> AppTest:
    return _open("5_q_learning.py")


def test_lesson3_shows_knobs_table_and_update_rule(lesson3):
    assert lesson3.title[0].value.startswith("5 · Q-learning")
    keys = {w.key for w in [*lesson3.slider, *lesson3.select_slider]}
    assert keys >= {"q.alpha", "q.gamma", "q.epsilon_start", "q.angle_bins", "q.velocity_bins"}
    assert lesson3.slider(key="q.alpha").label == "α (learning rate)"
    assert metrics(lesson3)["Env steps"] == "0"
    assert metrics(lesson3)["Table entries"] == f"{21 * 21 * 5:,}"
    assert len(lesson3.get("plotly_chart")) >= 4  # two maps, returns, epsilon, growth
    latex = [e.value.strip("$\n") for e in lesson3.latex]
    sarsa, q_learning = latex[:2]  # the gridworld's section comes first: eq. 6.7, then 6.8
    assert "Q(S_{t+1}, A_{t+1})" in sarsa and r"\max_a Q(S_{t+1}, a)" in q_learning
    first = next(t for t in latex if "d)" in t)  # the pendulum's first: Q* before the update
    assert first.startswith("Q^*(s, a) =") and "(1 - d)" in first
    text = " ".join(m.value for m in lesson3.markdown)
    assert "21 × 21 = 441 states × 5 actions = **2,205 entries**" in text  # states × actions
    assert "SARSA" in text and "off-policy" in text


def test_lesson3_step_trains_and_shows_the_numbers_of_the_last_update(lesson3):
    _step(lesson3, "q")
    assert metrics(lesson3)["Env steps"] == "1,000"
    update = _run(lesson3, "q").view.agent.last_update
    latex = " ".join(e.value for e in lesson3.latex)
    assert rf"\mathbf{{{update['q_new']:.3g}}}" in latex
    assert metrics(lesson3)["States visited"] != "0%"


def test_lesson3_live_knob_reaches_the_agent_without_restart(lesson3):
    steps = _run(lesson3, "q").view.steps
    ok(lesson3.slider(key="q.alpha").set_value(0.5).run())
    _step(lesson3, "q")
    trainer = _run(lesson3, "q").view
    assert trainer.agent.config.alpha == 0.5
    assert trainer.steps == steps + 1_000


def test_lesson3_changing_bins_rebuilds_the_table(lesson3):
    ok(lesson3.select_slider(key="q.angle_bins").set_value(9).run())
    assert _restarted(lesson3)
    assert metrics(lesson3)["Env steps"] == "0"
    assert _run(lesson3, "q").view.agent.q.shape == (9 * 21, 5)


# ------------------------------------------------------------------------- lesson 6
@pytest.fixture(scope="module")
def lesson4() -> AppTest:
    return _open("6_dqn.py")


def test_lesson4_shows_switches_charts_and_loss_beside_code(lesson4):
    assert lesson4.title[0].value.startswith("6 · DQN")
    assert {t.key for t in lesson4.toggle} >= {"dqn.replay", "dqn.target_network"}
    assert lesson4.select_slider(key="dqn.copy_every").value == 500
    assert any("self.q_targ" in c.value for c in lesson4.code)  # DQNAgent.update, read live
    # returns, Q vs MC, loss, target, two maps; and the linear section's four and Baird's two
    assert len(lesson4.get("plotly_chart")) == 12
    latex = " ".join(e.value for e in lesson4.latex)
    assert r"\ell\big(" in latex and ")^2" not in latex  # the Huber loss the code uses
    assert r"|\delta| - \tfrac12" in latex
    text = " ".join(m.value for m in lesson4.markdown)
    assert "semi-gradient" in text and "deadly triad" in text and "Double DQN" in text


def test_lesson4_step_trains(lesson4):
    _step(lesson4, "dqn")
    assert metrics(lesson4)["Env steps"] == "200"


def test_lesson4_target_switch_rebuilds_and_hides_its_period(lesson4):
    ok(lesson4.toggle(key="dqn.target_network").set_value(False).run())
    assert _restarted(lesson4)
    assert _run(lesson4, "dqn").view.config.target_network is False
    assert "dqn.copy_every" not in [s.key for s in lesson4.select_slider]
    _step(lesson4, "dqn")
    assert metrics(lesson4)["Env steps"] == "200"


def test_lesson4_replay_off_learns_from_the_first_step(lesson4):
    ok(lesson4.toggle(key="dqn.replay").set_value(False).run())
    config = _run(lesson4, "dqn").view.config
    assert (config.replay, config.learning_starts) == (False, 0)  # no buffer to fill
    assert not any("fill the replay buffer" in c.value for c in lesson4.caption)
    ok(lesson4.toggle(key="dqn.replay").set_value(True).run())
    assert _run(lesson4, "dqn").view.config.learning_starts == 1_000


def test_lesson4_live_learning_rate(lesson4):
    ok(lesson4.select_slider(key="dqn.lr").set_value(3e-4).run())
    assert not _restarted(lesson4)  # a live knob
    _step(lesson4, "dqn")
    optimiser = _run(lesson4, "dqn").view.agent.opt
    assert optimiser.param_groups[0]["lr"] == 3e-4


# ------------------------------------------------------------------------- lesson 8
@pytest.fixture(scope="module")
def lesson5() -> AppTest:
    return _open("8_dpg.py")


def test_lesson5_shows_the_correct_gradient_and_the_slice(lesson5):
    assert lesson5.title[0].value.startswith("8 · DPG")
    latex = [e.value for e in lesson5.latex]
    dpg = [x for x in latex if r"\nabla_\theta\, \mu_\theta(s)\;\nabla_a Q^\mu" in x]
    assert dpg and not any("log" in x for x in dpg)  # deterministic, in Silver et al.'s order
    joined = " ".join(latex)  # ... taught as the limit of the stochastic gradient
    assert r"\log \pi_\theta(a \mid s)" in joined and r"\log \pi_\theta(s)" not in joined
    assert any("actor_loss" in c.value for c in lesson5.code)
    config = _run(lesson5, "dpg").view.config
    assert (config.replay, config.target_networks) == (False, False)
    assert len(lesson5.get("plotly_chart")) == 4  # scene, Q slice, returns, losses


def test_lesson5_step_and_state_sliders(lesson5):
    _step(lesson5, "dpg")
    assert metrics(lesson5)["Env steps"] == "200"
    ok(lesson5.slider(key="dpg.theta").set_value(3.0).run())
    ok(lesson5.slider(key="dpg.thetadot").set_value(-4.0).run())
    assert any("∂Q/∂a" in c.value for c in lesson5.caption)
    assert metrics(lesson5)["Env steps"] == "200"  # looking elsewhere does not restart


def test_lesson5_switching_both_stabilisers_on_makes_ddpg(lesson5):
    ok(lesson5.toggle(key="dpg.replay").set_value(True).run())
    ok(lesson5.toggle(key="dpg.target_networks").set_value(True).run())
    config = _run(lesson5, "dpg").view.config
    assert config.replay and config.target_networks
    assert config.buffer_size > config.batch_size > 1  # a real buffer, minibatches
    from ddpg_core.agents import get_algo

    ddpg = get_algo("ddpg").config()  # replay takes DDPG's buffer, minibatch and warm-up
    for field in ("buffer_size", "batch_size", "learning_starts"):
        assert getattr(config, field) == getattr(ddpg, field), field
    assert lesson5.select_slider(key="dpg.tau").value == config.tau
    _step(lesson5, "dpg")
    assert metrics(lesson5)["Env steps"] == "200"
