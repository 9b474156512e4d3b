"""K environments stepped as one, for the batched engine: ``vector_envs(env_id, seeds)``.

Pendulum-v1 is ``PendulumArrays``, K pendulums as arrays. The pymunk cart-poles (one
physics space per env; pymunk cannot step several at once) and every other id are
``EnvLoop``: K gymnasium envs stepped one after another, behind the same interface
(``reset()``, ``step(actions)``, ``reset_done(done)``), so the engine has one loop.

``PendulumArrays`` is gymnasium's Pendulum-v1 for K pendulums at once.
The same dynamics, reward, clipping, start distribution and 200-step time limit as
``gymnasium.envs.classic_control.PendulumEnv`` under ``gymnasium.make("Pendulum-v1")``,
written once over a leading K instead of once per pendulum:

    u        = clip(a, -2, 2)
    r        = -(normalize(theta)^2 + 0.1 * theta_dot^2 + 0.001 * u^2)
    theta_dot' = clip(theta_dot + (3 g / (2 l) * sin(theta) + 3 / (m l^2) * u) * dt, -8, 8)
    theta'   = theta + theta_dot' * dt
    obs      = (cos theta', sin theta', theta_dot')  (float32)

with g = 10, m = l = 1, dt = 0.05. Pendulum k's starts come from its own generator, seeded as
gymnasium seeds an env (``reset(seed)`` once, then each later reset draws from the same
stream), so pendulum k is the env a single Trainer with that seed would step.
``tests/test_envs.py`` compares whole episodes with gymnasium's, step for step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

from ddpg_core.envs import make_env

MAX_SPEED, MAX_TORQUE, DT, G, M, L = 8.0, 2.0, 0.05, 10.0, 1.0, 1.0
HIGH = np.array([np.pi, 1.0])  # starts: theta in [-pi, pi], theta_dot in [-1, 1]
TIME_LIMIT = 200  # gymnasium.make's TimeLimit for Pendulum-v1


def angle_normalize(x: np.ndarray) -> np.ndarray:
    return ((x + np.pi) % (2 * np.pi)) - np.pi


class PendulumArrays:
    """K Pendulum-v1 envs: ``reset()``, then ``step(actions)`` and ``reset_done(done)``."""

    def __init__(self, seeds: Sequence[int]) -> None:
        self.rngs = [seeding.np_random(int(seed))[0] for seed in seeds]
        self.state = np.zeros((len(seeds), 2))  # (theta, theta_dot), float64 as gymnasium's
        self.elapsed = np.zeros(len(seeds), np.int64)

    def reset(self) -> np.ndarray:
        """Every pendulum at a fresh start; their observations, shape (K, 3)."""
        return self.reset_done(np.ones(len(self.rngs), bool))

    def reset_done(self, done: np.ndarray) -> np.ndarray:
        """Fresh starts for the pendulums where ``done``; every observation, shape (K, 3)."""
        for k in np.flatnonzero(done):
            self.state[k] = self.rngs[k].uniform(low=-HIGH, high=HIGH)
        self.elapsed[done] = 0
        return self._obs()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step of every pendulum under ``actions`` (K, 1): observations, rewards,
        terminated (never) and truncated (at ``TIME_LIMIT`` steps since the reset)."""
        th, thdot = self.state[:, 0], self.state[:, 1]
        u = np.clip(actions, -MAX_TORQUE, MAX_TORQUE)[:, 0]
        costs = angle_normalize(th) ** 2 + 0.1 * thdot**2 + 0.001 * (u**2)
        newthdot = thdot + (3 * G / (2 * L) * np.sin(th) + 3.0 / (M * L**2) * u) * DT
        newthdot = np.clip(newthdot, -MAX_SPEED, MAX_SPEED)
        self.state = np.stack([th + newthdot * DT, newthdot], axis=1)
        self.elapsed += 1
        never = np.zeros(len(self.rngs), bool)
        return self._obs(), -costs, never, self.elapsed >= TIME_LIMIT

    def _obs(self) -> np.ndarray:
        th, thdot = self.state[:, 0], self.state[:, 1]
        return np.stack([np.cos(th), np.sin(th), thdot], axis=1).astype(np.float32)


class VectorEnv(Protocol):
    """K envs as one: observations (K, obs_dim), rewards (K,), flags (K,) of bool."""

    def reset(self) -> np.ndarray: ...

    def reset_done(self, done: np.ndarray) -> np.ndarray: ...

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


class EnvLoop:
    """K envs of ``make_env(env_id)``, stepped one after another, as a ``VectorEnv``."""

    def __init__(self, env_id: str, seeds: Sequence[int]) -> None:
        self.envs: list[gym.Env] = [make_env(env_id) for _ in seeds]
        self.seeds = [int(seed) for seed in seeds]
        self.obs = np.zeros(0)

    def reset(self) -> np.ndarray:
        seeded = zip(self.envs, self.seeds, strict=True)
        self.obs = np.stack([env.reset(seed=seed)[0] for env, seed in seeded])
        return self.obs.copy()

    def reset_done(self, done: np.ndarray) -> np.ndarray:
        for k in np.flatnonzero(done):
            self.obs[k] = self.envs[k].reset()[0]  # the env's own stream of starts goes on
        return self.obs.copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        steps = [env.step(a) for env, a in zip(self.envs, actions, strict=True)]
        self.obs = np.stack([s[0] for s in steps])
        flags = [np.array([s[i] for s in steps], bool) for i in (2, 3)]
        return self.obs.copy(), np.array([s[1] for s in steps], np.float64), *flags


def vector_envs(env_id: str, seeds: Sequence[int]) -> VectorEnv:
    """K envs of ``make_env(env_id)`` with these start seeds: arrays for Pendulum-v1, else
    a loop."""
    return PendulumArrays(seeds) if env_id == "Pendulum-v1" else EnvLoop(env_id, seeds)
