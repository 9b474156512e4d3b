"""Unit tests: one rule for "diverged", the same in the single Trainer and the batched engine."""

import math

import numpy as np
import torch

from ddpg_core.agents import get_algo
from ddpg_core.batched import BatchedDDPG
from ddpg_core.divergence import problem, problems, q_limit
from ddpg_core.trainer import Trainer


def test_the_q_limit_is_ten_times_the_largest_discounted_sum():
    assert math.isclose(q_limit(16.3, 0.99), 16_300.0)
    assert q_limit(2.0, 1.0) == q_limit(2.0, 0.5) * 50 == 2_000.0  # horizon at most 100
    assert np.allclose(q_limit(np.array([1.0, 2.0]), np.array([0.9, 0.99])), [100.0, 2_000.0])


def test_a_problem_names_what_went_wrong_and_when():
    assert problem({"critic_loss": 1.0, "q_mean": -50.0}, 100.0, 7) is None
    assert problem({"critic_loss": math.nan, "q_mean": 0.0}, 100.0, 7) == (
        "critic loss became nan at step 7"
    )
    assert problem({"q_mean": -101.0}, 100.0, 7).startswith("predicted Q reached -101 at step 7")


def test_k_agents_at_once_get_the_verdict_and_reason_each_would_get_alone():
    stats = {
        "critic_loss": torch.tensor([1.0, math.inf, 2.0, 3.0, 1.0]),
        "actor_loss": torch.tensor([0.5, 0.5, math.nan, 0.5, 0.5]),
        "q_mean": torch.tensor([-10.0, -10.0, -10.0, -1e6, 99.0]),
    }
    limits = np.array([100.0, 100.0, 100.0, 100.0, 98.0])
    alone = {
        k: problem({key: float(v[k]) for key, v in stats.items()}, float(limits[k]), 3)
        for k in range(5)
    }
    assert problems(stats, limits, 3) == {k: why for k, why in alone.items() if why}
    assert sorted(problems(stats, limits, 3)) == [1, 2, 3, 4]


def test_both_engines_stop_a_run_whose_q_outgrows_the_rewards_at_the_same_step():
    config = get_algo("ddpg").config(learning_starts=100, batch_size=32, actor_lr=1.0,
                                     critic_lr=1.0, tau=1.0, gamma=1.0)  # fmt: skip
    trainer = Trainer("ddpg", config, "Pendulum-v1", 0, eval_every=200, eval_episodes=2)
    trainer.train(2_000)
    engine = BatchedDDPG([config], [0], "Pendulum-v1", eval_every=200, eval_episodes=2)
    engine.run(2_000)
    run = engine.runs[0]
    assert trainer.diverged and run.diverged_at == trainer.steps < 2_000
    assert run.reason.startswith("predicted Q reached")  # finite, but beyond any return
    assert trainer.history.reason.startswith(f"Training diverged: {run.reason}.")
