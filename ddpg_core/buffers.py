"""Experience replay: a fixed-size ring of transitions (s, a, r, s', terminated, truncated).

"The replay buffer is a finite sized cache R. Transitions were sampled from
the environment according to the exploration policy and the tuple
(s_t, a_t, r_t, s_t+1) was stored in the replay buffer. When the replay buffer
was full the oldest samples were discarded." (Lillicrap et al., 2015)

Storage is preallocated once, so adding a transition never allocates.
``terminated`` (the task ended: no future reward) and ``truncated`` (a time
limit cut the episode short: the future still counts) are kept apart, because
only the first stops the Bellman target from bootstrapping.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch


class Batch(NamedTuple):
    """A minibatch of transitions as float32 tensors (actions of discrete agents as int64)."""

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor
    truncated: torch.Tensor


class ReplayBuffer:
    """Preallocated ring buffer; the oldest transition is overwritten first.

    ``act_dim=0`` stores one integer action per transition (discrete agents).
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, seed: int | None = None):
        if capacity < 1:
            raise ValueError(f"buffer capacity must be at least 1; got {capacity}")
        self.capacity = capacity
        act_shape = (capacity, act_dim) if act_dim else (capacity,)
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.action = np.zeros(act_shape, dtype=np.float32 if act_dim else np.int64)
        self.reward = np.zeros(capacity, dtype=np.float32)
        self.terminated = np.zeros(capacity, dtype=np.float32)
        self.truncated = np.zeros(capacity, dtype=np.float32)
        self.rng = np.random.default_rng(seed)
        self.pos = 0
        self.size = 0
        self.added = 0  # transitions stored so far; those beyond capacity pushed out the oldest
        self.last_idx = np.zeros(0, dtype=np.int64)  # slots of the latest minibatch

    @classmethod
    def for_env(cls, env: gym.Env, capacity: int, seed: int | None = None) -> ReplayBuffer:
        """A buffer shaped for ``env``'s spaces (a discrete action space stores integers)."""
        obs_dim = env.observation_space.shape[0] if env.observation_space.shape else 1
        act_dim = env.action_space.shape[0] if env.action_space.shape else 0
        return cls(capacity, obs_dim, act_dim, seed)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward: float, next_obs, terminated: bool, truncated: bool) -> None:
        """Store one transition, dropping the oldest when full."""
        i = self.pos
        self.obs[i] = obs
        self.action[i] = action
        self.reward[i] = reward
        self.next_obs[i] = next_obs
        self.terminated[i] = terminated
        self.truncated[i] = truncated
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1

    def sample(self, batch_size: int) -> Batch:
        """A uniform random minibatch (with replacement) of ``batch_size`` transitions."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self._gather(self.rng.integers(0, self.size, size=batch_size))

    def latest(self, n: int = 1) -> Batch:
        """The ``n`` most recent transitions, oldest first: learning online, without replay."""
        n = min(n, self.size)
        return self._gather((self.pos - n + np.arange(n)) % self.capacity)

    def _gather(self, idx: np.ndarray) -> Batch:
        self.last_idx = idx
        fields = (
            self.obs,
            self.action,
            self.reward,
            self.next_obs,
            self.terminated,
            self.truncated,
        )
        return Batch(*(torch.from_numpy(f[idx]) for f in fields))


class ReplayRings:
    """K agents' replay buffers in one array with a leading K (the batched engine's): agent
    k's ring holds ``capacity[k]`` transitions and samples as a ``ReplayBuffer`` of that
    capacity with the same seed would (``tests/test_buffers.py`` checks it), so that its
    minibatches are the single Trainer's. ``truncated`` is not stored (its field is zeros):
    DDPG's target reads only ``terminated`` and bootstraps through a time limit."""

    def __init__(self, configs: list[Any], obs_space: gym.Space, act_space: gym.Space,
                 seeds: list[int], max_steps: int | None) -> None:  # fmt: skip
        self.capacity = np.array([c.buffer_size if c.replay else 1 for c in configs])
        self.replayed = np.array([c.replay for c in configs])
        room = int(self.capacity.max())
        room = room if max_steps is None else min(room, max_steps)  # never more than it will hold
        k, od, ad = len(configs), obs_space.shape[0], act_space.shape[0]
        self.obs = np.zeros((k, room, od), np.float32)
        self.next_obs = np.zeros((k, room, od), np.float32)
        self.action = np.zeros((k, room, ad), np.float32)
        self.reward = np.zeros((k, room), np.float32)
        self.terminated = np.zeros((k, room), np.float32)
        self.capacity = np.minimum(self.capacity, room)
        self.pos, self.size = np.zeros(k, np.int64), np.zeros(k, np.int64)
        self.rngs = [np.random.default_rng(s) for s in seeds]

    def add(self, obs, action, reward, next_obs, terminated) -> None:
        """One transition of every agent (each argument with a leading K), into its ring."""
        rows, i = np.arange(len(self.pos)), self.pos
        self.obs[rows, i], self.action[rows, i], self.reward[rows, i] = obs, action, reward
        self.next_obs[rows, i], self.terminated[rows, i] = next_obs, terminated
        self.pos = (i + 1) % self.capacity
        self.size = np.minimum(self.size + 1, self.capacity)

    def sample(self, n: int) -> Batch:
        """Each agent's minibatch: n uniform draws from its ring (as ReplayBuffer.sample),
        or, without replay, its last transition n times."""
        idx = np.stack([
            rng.integers(0, size, size=n) if replayed
            else np.full(n, (pos - 1) % cap)
            for rng, size, replayed, pos, cap in zip(
                self.rngs, self.size, self.replayed, self.pos, self.capacity, strict=True)
        ])  # fmt: skip
        rows = np.arange(len(idx))[:, None]
        fields = (self.obs, self.action, self.reward, self.next_obs, self.terminated)
        tensors = [torch.from_numpy(f[rows, idx]) for f in fields]
        return Batch(*tensors, truncated=torch.zeros_like(tensors[2]))
