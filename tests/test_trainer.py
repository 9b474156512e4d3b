"""Smoke tests: every algorithm through the one Trainer, a few hundred steps each."""

import gymnasium as gym
import numpy as np
import pytest

from ddpg_core.agents import get_algo
from ddpg_core.callbacks import StateRecorder
from ddpg_core.config import ConfigError
from ddpg_core.envs import BALANCE_ID, make_env
from ddpg_core.evaluation import discounted_returns, solve_threshold
from ddpg_core.trainer import Trainer

SMOKE = {
    "ddpg": dict(learning_starts=100, batch_size=32),
    "td3": dict(learning_starts=100, batch_size=32),
    "dpg": {},
    "dqn": dict(learning_starts=100, batch_size=32),
    "qlearning": {},
}


def _trainer(algo="ddpg", seed=0, env_id="Pendulum-v1", **changes):
    config = get_algo(algo).config(**{**SMOKE[algo], **changes})
    return Trainer(algo, config, env_id, seed, eval_every=200, eval_episodes=2, log_every=50)


@pytest.mark.parametrize("algo", list(SMOKE))
def test_every_algorithm_runs_and_records_history(algo):
    trainer = _trainer(algo)
    assert trainer.run(steps=400) == 400
    history = trainer.history
    assert trainer.steps == 400 and history.status == "running"
    cfg = trainer.config
    assert trainer.updates == (400 - cfg.learning_starts) * cfg.updates_per_step
    assert [e["step"] for e in history.episodes] == [200, 400]  # Pendulum truncates at 200
    assert all(e["length"] == 200 for e in history.episodes)
    assert [e["step"] for e in history.evals] == [200, 400]
    assert np.isfinite([e["return_mean"] for e in history.evals]).all()
    assert history.metrics["step"] == [50, 100, 150, 200, 250, 300, 350, 400]
    loss = "critic_loss" if algo in ("ddpg", "td3", "dpg") else "td_loss"  # value-based: no critic
    assert np.isfinite(history.metrics[loss][-1])


@pytest.mark.parametrize("algo", ["ddpg", "td3", "dqn"])
def test_same_seed_same_history(algo):
    a, b = _trainer(algo, seed=3), _trainer(algo, seed=3)
    a.run(steps=300)
    b.run(steps=150)
    b.run(steps=150)  # chunking must not change the numbers
    assert _numbers(a) == _numbers(b)
    c = _trainer(algo, seed=4)
    c.run(steps=300)
    assert _numbers(c) != _numbers(a)


def _numbers(trainer):
    """The History without its wall-clock times, which no seed controls."""
    history = trainer.history.to_dict()
    history["evals"] = [{k: v for k, v in e.items() if k != "wall_s"} for e in history["evals"]]
    return history


def test_train_stops_at_its_steps_and_budget_chunks_change_nothing():
    whole, sliced = _trainer("ddpg", seed=5), _trainer("ddpg", seed=5)
    assert whole.train(500) and whole.steps == 500
    while not sliced.train(500, budget_s=0.01):  # stopped by the clock, resumed, ...
        assert 0 < sliced.steps < 500
    assert _numbers(sliced) == _numbers(whole)
    assert whole.train(500) and whole.steps == 500  # finished: nothing more to do


def test_train_stops_at_the_evaluation_that_reached_the_line():
    trainer = _trainer("ddpg", seed=5)
    trainer.run(steps=400)
    line = max(e["return_mean"] for e in trainer.history.evals)  # the best of steps 200, 400
    fresh = _trainer("ddpg", seed=5)
    assert fresh.train(10_000, until_return=line)
    first = next(e["step"] for e in trainer.history.evals if e["return_mean"] >= line)
    assert fresh.steps == first and fresh.history.evals[-1]["return_mean"] >= line


def test_train_stops_at_a_divergence():
    trainer = _trainer("ddpg", actor_lr=1.0, critic_lr=1.0, tau=1.0, gamma=1.0)
    assert trainer.train(3_000) and trainer.diverged and trainer.steps < 3_000


def test_cart_pole_balance_runs_with_ddpg():
    trainer = _trainer("ddpg", env_id=BALANCE_ID)
    trainer.run(steps=300)
    assert trainer.history.episodes  # random warm-up drops the pole quickly
    assert all(e["length"] < 500 for e in trainer.history.episodes)


def test_budget_run_stops_in_time_and_counts_wall_time():
    trainer = _trainer("ddpg")
    done = trainer.run(budget_s=0.3)
    assert 0 < done == trainer.steps
    assert 0.3 <= trainer.wall_s < 2.0


def test_live_knobs_apply_at_next_chunk_and_structural_ones_are_refused():
    trainer = _trainer("ddpg")
    trainer.run(steps=150)
    faster = get_algo("ddpg").config(**{**SMOKE["ddpg"], "actor_lr": 5e-4, "tau": 0.05})
    trainer.set_config(faster)
    assert trainer.config.tau == 0.03  # the default: the chunk under way keeps its knobs
    trainer.run(steps=10)
    assert trainer.config.tau == 0.05
    assert trainer.agent.actor_opt.param_groups[0]["lr"] == 5e-4
    with pytest.raises(ConfigError, match="hidden_sizes needs a new run"):
        trainer.set_config(get_algo("ddpg").config(**SMOKE["ddpg"], hidden_sizes=(32, 32)))


@pytest.mark.parametrize(
    ("algo", "changes"),
    [
        ("ddpg", dict(actor_lr=1.0, critic_lr=1.0, tau=1.0, gamma=1.0)),
        ("dpg", dict(actor_lr=1.0, critic_lr=1.0, gamma=1.0)),
        ("dqn", dict(lr=1.0, gamma=1.0, target_network=False)),
    ],
)
def test_divergence_is_detected_not_raised(algo, changes):
    trainer = _trainer(algo, **changes)
    trainer.run(steps=3000)
    assert trainer.diverged
    assert trainer.steps < 3000  # it stopped by itself
    assert "Training diverged" in trainer.history.reason
    assert trainer.run(steps=10) == 0  # a diverged run stays stopped


def test_evaluation_is_deterministic_on_fixed_seeds():
    trainer = _trainer("ddpg")
    trainer.run(steps=150)
    first, second = trainer.evaluate(), trainer.evaluate()
    assert first["return_mean"] == second["return_mean"]
    assert first["q_pred"] == second["q_pred"] and np.isfinite(first["mc_return"])


def test_a_state_recorder_keeps_the_last_episode():
    config = get_algo("ddpg").config(**SMOKE["ddpg"])
    trainer = Trainer("ddpg", config, "Pendulum-v1", 0, eval_every=10_000,
                      callbacks=(StateRecorder,))  # fmt: skip
    trainer.run(steps=250)
    states = trainer.callback(StateRecorder)
    assert len(states.last_episode_states) == 200 and len(states.episode_states) == 50
    assert states.last_episode_states[0].shape == (2,)  # (theta, theta_dot)
    assert Trainer("ddpg", config, "Pendulum-v1", 0).callback(StateRecorder) is None


def test_monte_carlo_return_bootstraps_at_the_time_limit_like_the_critic():
    """A critic that is exactly right must lie on the Monte Carlo line, cut or not."""
    from ddpg_core.evaluation import run_greedy_episodes

    class Constant:  # a 'critic' that is right for a reward of -1 per step forever
        gamma = 0.9

        def act_batch(self, obs):
            return np.zeros((len(obs), 1), np.float32)

        def q_values(self, obs, actions):
            return np.full(len(obs), -1.0 / (1 - self.gamma))

    class MinusOne(gym.Wrapper):
        def step(self, action):
            obs, _, terminated, truncated, info = self.env.step(action)
            return obs, -1.0, terminated, truncated, info

    envs = [MinusOne(make_env("Pendulum-v1")) for _ in range(2)]
    _, q_pred, mc = run_greedy_episodes(Constant(), envs, Constant.gamma)
    assert mc == pytest.approx(q_pred) == pytest.approx(-10.0)


def test_discounted_returns_and_thresholds():
    np.testing.assert_allclose(discounted_returns([1.0, 1.0, 1.0], 0.5), [1.75, 1.5, 1.0])
    # cut by a time limit: the return bootstraps from the value of the state after the cut
    np.testing.assert_allclose(discounted_returns([1.0, 1.0], 0.5, tail=4.0), [2.5, 3.0])
    assert solve_threshold("Pendulum-v1") == -200.0
    assert solve_threshold(BALANCE_ID) == 475.0


def test_trainer_refuses_mismatched_config():
    with pytest.raises(ConfigError, match="DQNConfig"):
        Trainer("dqn", get_algo("ddpg").config(), "Pendulum-v1")
