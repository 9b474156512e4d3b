"""K environments stepped as one: ``as_vector(envs, seeds)`` (the batched engine's
training envs, and the greedy episodes of every evaluation).

Plain Pendulum-v1 envs (``make_env``'s, with no discretising view) become
``PendulumArrays``, K pendulums as arrays. The pymunk cart-poles (one physics space per
env; pymunk cannot step several at once) and every other env are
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
from typing import ClassVar, Protocol

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.pendulum import PendulumEnv
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from gymnasium.wrappers import TimeLimit

from ddpg_core.envs import PENDULUM_VECTOR_ID, physical_state

MAX_SPEED, MAX_TORQUE, DT, G, M, L = 8.0, 2.0, 0.05, 10.0, 1.0, 1.0
HIGH = np.array([np.pi, 1.0])  # starts: theta in [-pi, pi], theta_dot in [-1, 1]
TIME_LIMIT = 200  # gymnasium.make's TimeLimit for Pendulum-v1
PENDULUM_IDS = ("Pendulum-v1", PENDULUM_VECTOR_ID)  # gymnasium's, and the same with make_vec
Step = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # obs, reward, terminated, truncated


class VectorEnv(Protocol):
    """K envs as one: observations (K, obs_dim), rewards (K,), flags (K,) of bool.
    ``step(actions, rows)`` steps the envs ``rows`` only (all: None), one action each."""

    def reset(self) -> np.ndarray: ...

    def reset_done(self, done: np.ndarray) -> np.ndarray: ...

    def step(self, actions: np.ndarray, rows: np.ndarray | None = None) -> Step: ...

    def physical_state(self, k: int) -> np.ndarray: ...


def angle_normalize(x: np.ndarray) -> np.ndarray:
    return ((x + np.pi) % (2 * np.pi)) - np.pi


def _squared(x: np.ndarray) -> np.ndarray:
    """x ** 2 element by element as numpy scalars square (libm's ``pow``), as gymnasium's
    step does: numpy's array square differs from it in the last bit for about 1 value in
    1,200, and the rewards are to be gymnasium's to the bit."""
    return np.array([v**2 for v in x], dtype=x.dtype)


class PendulumArrays:
    """K Pendulum-v1 envs: ``reset()``, then ``step(actions)`` and ``reset_done(done)``."""

    def __init__(self, seeds: Sequence[int | None], time_limit: int = TIME_LIMIT) -> None:
        self.rngs = [seeding.np_random(None if seed is None else int(seed))[0] for seed in seeds]
        self.time_limit = time_limit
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

    def step(self, actions: np.ndarray, rows: np.ndarray | None = None) -> Step:
        """One step of the pendulums ``rows`` (all: None) under ``actions`` (one row each):
        observations, rewards, terminated (never) and truncated (at ``time_limit`` steps
        since the reset)."""
        at = slice(None) if rows is None else rows
        th, thdot = self.state[at, 0], self.state[at, 1]
        u = np.clip(actions, -MAX_TORQUE, MAX_TORQUE)[:, 0]
        costs = _squared(angle_normalize(th)) + 0.1 * _squared(thdot) + 0.001 * _squared(u)
        newthdot = thdot + (3 * G / (2 * L) * np.sin(th) + 3.0 / (M * L**2) * u) * DT
        newthdot = np.clip(newthdot, -MAX_SPEED, MAX_SPEED)
        self.state[at] = np.stack([th + newthdot * DT, newthdot], axis=1)
        self.elapsed[at] += 1
        never = np.zeros(len(costs), bool)
        return self._obs()[at], -costs, never, self.elapsed[at] >= self.time_limit

    def physical_state(self, k: int) -> np.ndarray:
        """Pendulum k's (theta, theta_dot), as ``envs.physical_state`` gives an env's."""
        return self.state[k].copy()

    def _obs(self) -> np.ndarray:
        th, thdot = self.state[:, 0], self.state[:, 1]
        return np.stack([np.cos(th), np.sin(th), thdot], axis=1).astype(np.float32)


class PendulumVectorEnv(gym.vector.VectorEnv):
    """``PendulumArrays`` behind gymnasium's ``VectorEnv`` API: the ``vector_entry_point`` of
    ``ddpg_core/Pendulum-v1`` (``envs._register``), so that
    ``gym.make_vec("ddpg_core/Pendulum-v1", K)`` steps as
    ``gym.make_vec("Pendulum-v1", K, vectorization_mode="sync")`` does: ``reset(seed=s)``
    seeds env i with s + i (a list: one int per env), ``reset()`` goes on with each env's
    stream, and an env that ended is reset at the next ``step`` (gymnasium's next-step
    autoreset: that step gives its fresh start, reward 0 and no flags). Not offered: a
    partial reset (``options``), ``None`` in a list of seeds, rendering, another g.
    ``tests/test_envs.py`` compares the two step for step."""

    metadata: ClassVar[dict] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, max_episode_steps: int = TIME_LIMIT) -> None:
        single = PendulumEnv()
        self.time_limit = max_episode_steps
        self.num_envs = num_envs
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(single.observation_space, num_envs)
        self.action_space = batch_space(single.action_space, num_envs)
        self.arrays = PendulumArrays([None] * num_envs, max_episode_steps)
        self.ended = np.zeros(num_envs, bool)

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        if options:
            raise ValueError("PendulumVectorEnv resets every env: it takes no options")
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else seed
            if len(seeds) != self.num_envs or any(s is None for s in seeds):
                raise ValueError(f"reset needs one int seed per env ({self.num_envs})")
            self.arrays = PendulumArrays(seeds, self.time_limit)
        self.ended[:] = False
        return self.arrays.reset(), {}

    def step(self, actions: np.ndarray):
        playing = np.flatnonzero(~self.ended)
        obs, rewards = self.arrays.reset_done(self.ended), np.zeros(self.num_envs)
        flags = np.zeros((2, self.num_envs), bool)
        obs[playing], rewards[playing], *now = self.arrays.step(actions[playing], playing)
        flags[:, playing] = now
        self.ended = flags[0] | flags[1]
        return obs, rewards, flags[0], flags[1], {}


class EnvLoop:
    """K gymnasium envs, stepped one after another, as a ``VectorEnv``: ``reset`` gives env
    k ``seeds[k]``, and its later resets go on with its own stream."""

    def __init__(self, envs: Sequence[gym.Env], seeds: Sequence[int]) -> None:
        self.envs = list(envs)
        self.seeds = [int(seed) for seed in seeds]
        self.obs = np.zeros(0)

    def reset(self) -> np.ndarray:
        seeded = zip(self.envs, self.seeds, strict=True)
        self.obs = np.stack([env.reset(seed=seed)[0] for env, seed in seeded])
        return self.obs.copy()

    def reset_done(self, done: np.ndarray) -> np.ndarray:
        for k in np.flatnonzero(done):
            self.obs[k] = self.envs[k].reset()[0]
        return self.obs.copy()

    def step(self, actions: np.ndarray, rows: np.ndarray | None = None) -> Step:
        rows = np.arange(len(self.envs)) if rows is None else rows
        steps = [self.envs[k].step(a) for k, a in zip(rows, actions, strict=True)]
        self.obs[rows] = np.stack([s[0] for s in steps])
        flags = [np.array([s[i] for s in steps], bool) for i in (2, 3)]
        return self.obs[rows], np.array([s[1] for s in steps], np.float64), *flags

    def physical_state(self, k: int) -> np.ndarray:
        return physical_state(self.envs[k])


def as_vector(envs: Sequence[gym.Env], seeds: Sequence[int]) -> VectorEnv:
    """These envs as one: arrays where each is a plain ``make_env("Pendulum-v1")`` (no
    discretising view, gymnasium's g), else a loop over them."""
    plain = all(_plain_pendulum(env) for env in envs)
    return PendulumArrays(seeds) if plain else EnvLoop(envs, seeds)


def _plain_pendulum(env: gym.Env) -> bool:
    spec = env.spec
    return (isinstance(env, TimeLimit) and spec is not None and spec.id in PENDULUM_IDS
            and spec.max_episode_steps == TIME_LIMIT and env.unwrapped.g == G)  # fmt: skip
