"""The (angle, angular velocity) plane of each environment with a pole, for value pictures.

The lessons draw networks over angle x angular velocity with the rest of the state held at
rest (``ddpg_core.probe`` evaluates them there). ``ANGLE_GRIDS`` says, per environment, how
far that plane reaches and how a (theta, thetadot) pair becomes an observation. For the
environments with a discrete angle view (``ANGLE_VIEWS``) both come from that view: the
(cos, sin) pair where the view reads it, and for the cart-poles the view's bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ddpg_core.envs import ANGLE_VIEWS, BALANCE_ID, SWINGUP_ID

CART_AT_REST = "cart at rest in the centre"


@dataclass(frozen=True)
class AngleGrid:
    """Observations over angle x angular velocity, the rest of the state held at rest."""

    obs: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (theta, thetadot) -> observations
    theta_max: float
    thetadot_max: float
    note: str = ""  # what "at rest" means here, for a caption


def _cos_sin_obs(prefix: int) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Observations [0] * prefix + [cos theta, sin theta, thetadot]."""

    def make(theta: np.ndarray, thetadot: np.ndarray) -> np.ndarray:
        zeros = [np.zeros_like(theta)] * prefix
        return np.stack([*zeros, np.cos(theta), np.sin(theta), thetadot], axis=-1)

    return make


def _inverted_pendulum_obs(theta: np.ndarray, thetadot: np.ndarray) -> np.ndarray:
    zeros = np.zeros_like(theta)
    return np.stack([zeros, theta, zeros, thetadot], axis=-1)  # [x, angle, x_dot, angle_dot]


def _view_grid(env_id: str, reach: tuple[float, float] | None = None, note: str = "") -> AngleGrid:
    """The grid of an environment with a discrete angle view (which ends in theta, thetadot):
    its (cos, sin) pair where the view reads it, out to the view's bounds unless ``reach``."""
    view = ANGLE_VIEWS[env_id]
    theta_max, thetadot_max = reach or (view.high[-2], view.high[-1])
    return AngleGrid(_cos_sin_obs(view.cos_index), theta_max, thetadot_max, note)


ANGLE_GRIDS: dict[str, AngleGrid] = {
    # Pendulum's view has no bounds of its own: its observation space's, [-pi, pi) x [-8, 8]
    "Pendulum-v1": _view_grid("Pendulum-v1", (math.pi, 8.0)),
    BALANCE_ID: _view_grid(BALANCE_ID, note=CART_AT_REST),
    SWINGUP_ID: _view_grid(SWINGUP_ID, note=CART_AT_REST),
    "InvertedPendulum-v5": AngleGrid(_inverted_pendulum_obs, 0.2, 2.0, CART_AT_REST),
}


@dataclass(frozen=True)
class StateAxes:
    """Two axes of an environment's state, read off a batch of observations: what the
    replay buffer's scatter plots (the pendulum's angle and speed, the cart's position
    and the pole's angle)."""

    x_title: str
    y_title: str
    read: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]  # obs (n, d) -> (x, y)
    observation: str  # what the numbers of an observation are, in order (LaTeX)


def _pendulum_axes(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.arctan2(obs[:, 1], obs[:, 0]), obs[:, 2]  # [cos, sin, thetadot]


def _cart_pole_axes(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return obs[:, 0], np.arctan2(obs[:, 3], obs[:, 2])  # [x, x_dot, cos, sin, thetadot]


def _inverted_pendulum_axes(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return obs[:, 0], obs[:, 1]  # [x, angle, x_dot, angle_dot]


_CART_AXES = ("cart position x (m)", "pole angle θ (rad, 0 = upright)")
_CART_OBS = r"(x, \dot x, \cos\theta, \sin\theta, \dot\theta)"
STATE_AXES: dict[str, StateAxes] = {
    "Pendulum-v1": StateAxes("angle θ (rad, 0 = upright)", "angular velocity θ̇ (rad/s)",
                             _pendulum_axes, r"(\cos\theta, \sin\theta, \dot\theta)"),
    BALANCE_ID: StateAxes(*_CART_AXES, _cart_pole_axes, _CART_OBS),
    SWINGUP_ID: StateAxes(*_CART_AXES, _cart_pole_axes, _CART_OBS),
    "InvertedPendulum-v5": StateAxes(*_CART_AXES, _inverted_pendulum_axes,
                                     r"(x, \theta, \dot x, \dot\theta)"),
}  # fmt: skip
