"""Extreme knobs: any value a learner can type either builds a config or gets a ConfigError,
and any config that builds can train a chunk without raising (diverging is allowed, and
reported)."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ddpg_core.agents import get_algo
from ddpg_core.config import ConfigError
from ddpg_core.trainer import Trainer

ANY_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, -1.0, 1e-12, 1e12]),
)
DDPG_EXTREMES = {
    "tau": st.sampled_from([1e-6, 1e-3, 1.0]),
    "gamma": st.sampled_from([0.0, 0.5, 0.99, 1.0]),
    "actor_lr": st.sampled_from([1e-6, 1e-3, 1.0]),
    "critic_lr": st.sampled_from([1e-6, 1e-3, 1.0]),
    "batch_size": st.sampled_from([1, 256]),
    "buffer_size": st.sampled_from([1, 100, 1_000_000]),
    "noise": st.sampled_from(["ou", "gaussian"]),
    "sigma": st.sampled_from([0.0, 1.0, 5.0]),
    "theta": st.sampled_from([0.0, 10.0]),
    "hidden_sizes": st.sampled_from([(1,), (1, 1), (256, 256)]),
    "critic_action_layer": st.sampled_from([1, 2]),
    "learning_starts": st.sampled_from([0, 50]),
}


@settings(max_examples=200, deadline=None)
@given(field=st.sampled_from(["tau", "gamma", "actor_lr", "critic_lr", "sigma", "theta"]),
       value=ANY_NUMBER)  # fmt: skip
def test_any_number_builds_or_is_refused_in_words(field, value):
    try:
        config = get_algo("ddpg").config(**{field: value})
    except ConfigError as err:
        assert field in str(err)
    else:
        assert math.isfinite(getattr(config, field))


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(changes=st.fixed_dictionaries({}, optional=DDPG_EXTREMES))
def test_extreme_ddpg_configs_train_a_chunk_without_raising(changes):
    try:
        config = get_algo("ddpg").config(**changes)
    except ConfigError:
        return  # e.g. the paper critic with one hidden layer: refused in words
    trainer = Trainer("ddpg", config, "Pendulum-v1", seed=0, eval_every=100, eval_episodes=1)
    trainer.run(steps=120)
    assert trainer.steps <= 120
    if trainer.diverged:
        assert trainer.history.reason.startswith("Training diverged")


@pytest.mark.parametrize(
    ("algo", "changes"),
    [
        ("dqn", dict(lr=1.0, gamma=1.0, batch_size=1, buffer_size=1, n_action_bins=101)),
        ("dqn", dict(replay=False, target_network=False, epsilon_start=0.0, epsilon_end=0.0)),
        ("qlearning", dict(alpha=1.0, gamma=1.0, obs_bins=(2, 2), n_action_bins=2)),
        ("qlearning", dict(obs_bins=(100, 100), n_action_bins=101, init_q=1e6)),
        ("dpg", dict(actor_lr=1.0, critic_lr=1.0, gamma=1.0, sigma=5.0)),
        ("td3", dict(actor_lr=1.0, critic_lr=1.0, gamma=1.0, target_noise=5.0, policy_delay=100)),
        ("td3", dict(target_noise=0.0, target_noise_clip=0.0, batch_size=1, buffer_size=1)),
    ],
)
def test_extreme_value_based_dpg_and_td3_configs_run(algo, changes):
    trainer = Trainer(algo, get_algo(algo).config(**changes), "Pendulum-v1", eval_every=100,
                      eval_episodes=1)  # fmt: skip
    trainer.run(steps=150)
    assert trainer.steps <= 150 and trainer.history.status in {"running", "diverged"}
