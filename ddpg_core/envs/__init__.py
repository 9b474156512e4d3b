"""Environments: the pymunk cart-pole, its registration, and the discrete views.

Importing this package registers `ddpg_core/CartPoleBalance-v0` and
`ddpg_core/CartPoleSwingUp-v0` with gymnasium (once: importing again is harmless), and
`ddpg_core/Pendulum-v1`: gymnasium's Pendulum-v1 whose `gym.make_vec` steps K pendulums as
arrays (`envs.vector.PendulumVectorEnv`); the lessons train on `Pendulum-v1` itself.
`make_env` builds any registered environment, optionally with discrete actions and/or
discrete observations for the value-based lessons.
`ddpg_core.envs.views` holds the (angle, angular velocity) grids the value pictures use.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from ddpg_core.envs.cartpole import CartPoleEnv
from ddpg_core.envs.wrappers import (
    AngleObservation,
    DiscretizeAction,
    DiscretizeObservation,
    PendulumAngleObservation,
)

__all__ = [
    "ANGLE_VIEWS",
    "BALANCE_ID",
    "CART_POLE_BOUNDS",
    "PENDULUM_VECTOR_ID",
    "SWINGUP_ID",
    "AngleObservation",
    "AngleView",
    "CartPoleEnv",
    "DiscretizeAction",
    "DiscretizeObservation",
    "PendulumAngleObservation",
    "action_values",
    "make_env",
    "physical_state",
    "set_physical_state",
    "state_grid",
]

BALANCE_ID = "ddpg_core/CartPoleBalance-v0"
SWINGUP_ID = "ddpg_core/CartPoleSwingUp-v0"
PENDULUM_VECTOR_ID = "ddpg_core/Pendulum-v1"  # for gym.make_vec (envs.vector.PendulumVectorEnv)


def _register() -> None:
    """Register the cart-poles and the vectorised pendulum's id with gymnasium, unless
    already there (a re-import, a reload)."""
    # balance: 95 % of the 500 an episode can earn (CartPole-v1's 475 of 500); swing-up:
    # 80 %, as the pole must first be swung up, which takes part of every episode
    for env_id, task, reward_threshold in (
        (BALANCE_ID, "balance", 475.0),
        (SWINGUP_ID, "swingup", 400.0),
    ):
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="ddpg_core.envs.cartpole:CartPoleEnv",
                kwargs={"task": task},
                max_episode_steps=500,
                reward_threshold=reward_threshold,
            )
    if PENDULUM_VECTOR_ID not in gym.registry:  # gymnasium's Pendulum-v1, with arrays for K
        gym.register(
            id=PENDULUM_VECTOR_ID,
            entry_point="gymnasium.envs.classic_control.pendulum:PendulumEnv",
            vector_entry_point="ddpg_core.envs.vector:PendulumVectorEnv",
            max_episode_steps=200,
        )


_register()


@dataclass(frozen=True)
class AngleView:
    """How `make_env(discrete_obs=...)` sees an environment with an angle in (cos, sin).

    `cos_index` is where the pair sits (see `AngleObservation`); `low` and `high` bound the
    grid over the angle view's observation (None: the space's own bounds, when finite).
    """

    cos_index: int
    low: tuple[float, ...] | None = None
    high: tuple[float, ...] | None = None


# The cart-poles' state bounds in metres, m/s, rad and rad/s: the track, speeds seen under
# random actions, and for balance only the angles before termination (12 degrees). The
# discrete angle views and the value pictures (``views.ANGLE_GRIDS``) both reach this far.
CART_POLE_BOUNDS: dict[str, tuple[float, float, float, float]] = {
    BALANCE_ID: (CartPoleEnv.x_threshold, 2.0, CartPoleEnv.theta_threshold, 3.0),
    SWINGUP_ID: (CartPoleEnv.x_threshold, 5.0, math.pi, 10.0),
}


def _scaled_high(x: float, x_dot: float, theta: float, theta_dot: float) -> tuple[float, ...]:
    """Bounds in metres, m/s, rad and rad/s, in the units the cart-pole observes them."""
    sx, sv, sw = CartPoleEnv.obs_scales
    return (x / sx, x_dot / sv, theta, theta_dot / sw)


def _cart_pole_view(env_id: str) -> AngleView:
    high = _scaled_high(*CART_POLE_BOUNDS[env_id])
    return AngleView(2, tuple(-h for h in high), high)


ANGLE_VIEWS: dict[str, AngleView] = {
    # [theta, theta_dot] over Pendulum's own bounds: [-pi, pi) x [-8, 8]
    "Pendulum-v1": AngleView(0),
    PENDULUM_VECTOR_ID: AngleView(0),  # the same pendulum
    # [x, x_dot, theta, theta_dot] over CART_POLE_BOUNDS (x, x_dot and theta_dot scaled as
    # CartPoleEnv.observe does)
    BALANCE_ID: _cart_pole_view(BALANCE_ID),
    SWINGUP_ID: _cart_pole_view(SWINGUP_ID),
}


def make_env(
    env_id: str,
    *,
    discrete_actions: int | Sequence[int] | None = None,
    discrete_obs: int | Sequence[int] | None = None,
    render_mode: str | None = None,
    **kwargs: Any,
) -> gym.Env:
    """`gymnasium.make(env_id, render_mode=..., **kwargs)` with the discrete views applied.

    - `discrete_actions=n`: `DiscretizeAction(env, n)`, n evenly spaced actions per
      dimension from low to high. None (default): continuous actions.
    - `discrete_obs=bins` (an int, or one per dimension): for the ids in `ANGLE_VIEWS`
      (the pendulum and the two cart-poles) first `AngleObservation`, then
      `DiscretizeObservation` over that view's bounds; for any other id,
      `DiscretizeObservation` over the raw observation space's bounds, which must be finite.
      None (default): continuous observations.
    """
    env = gym.make(env_id, render_mode=render_mode, **kwargs)
    if discrete_actions is not None:
        env = DiscretizeAction(env, discrete_actions)
    if discrete_obs is not None:
        view = ANGLE_VIEWS.get(env_id)
        if view is None:
            env = DiscretizeObservation(env, discrete_obs)
        else:
            env = AngleObservation(env, view.cos_index)
            env = DiscretizeObservation(env, discrete_obs, view.low, view.high)
    return env


def physical_state(env: gym.Env) -> np.ndarray:
    """The simulator's state for drawing: pendulum (theta, thetadot), cart-pole, or MuJoCo qpos."""
    inner = env.unwrapped
    data = getattr(inner, "data", None)
    state = data.qpos if data is not None else inner.state
    return np.array(state, dtype=np.float64)


def set_physical_state(env: gym.Env, state: np.ndarray) -> None:
    """Put ``physical_state``'s value back, for drawing (MuJoCo: qpos only, no physics step)."""
    inner = env.unwrapped
    data = getattr(inner, "data", None)
    if data is not None:
        data.qpos[:] = state
    else:
        inner.state = tuple(state) if isinstance(inner.state, tuple) else np.array(state)


def action_values(env: gym.Env) -> np.ndarray:
    """The continuous action behind each index of an env with discrete actions
    (`make_env(discrete_actions=...)`), shape `(n, act_dim)`: `DiscretizeAction`'s table."""
    return env.get_wrapper_attr("action_values")


def state_grid(env: gym.Env) -> DiscretizeObservation:
    """The grid of an env with discrete observations (`make_env(discrete_obs=...)`): its
    `grid_shape`, `bin_centers`, and `decode(index)`, the centre of a cell."""
    while not isinstance(env, DiscretizeObservation):
        if not isinstance(env, gym.Wrapper):
            raise ValueError("this environment has no discrete observations")
        env = env.env
    return env
