"""What the replay buffer holds, as a bounded sample a page can draw quickly.

``buffer_view(trainer)`` runs where the buffer is (the trainer's worker process) and
returns at most ``MAX_POINTS`` stored observations, a uniform sample when the buffer holds
more, with each one's age and reward, the observations of the latest minibatch, and the
counts a learner asks about: size and capacity, transitions still there from the random
warm-up, and how many the full buffer has already pushed out (oldest first, as in
Lillicrap et al., 2015: "When the replay buffer was full the oldest samples were
discarded"). Drawing the sample uses its own random generator: looking does not change
the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ddpg_core.buffers import ReplayBuffer

MAX_POINTS = 1_000  # enough to see where the states lie; each costs the browser an SVG path


@dataclass
class BufferView:
    """A sample of a replay buffer's contents and its counts."""

    capacity: int
    size: int  # transitions stored now
    added: int  # transitions stored since the run began
    warmup: int  # of those stored now, how many came from the random warm-up
    obs: np.ndarray  # (k, obs_dim): the shown transitions' states s
    age: np.ndarray  # (k,): how many transitions were stored after each (0: the newest)
    reward: np.ndarray  # (k,)
    batch_obs: np.ndarray  # (n, obs_dim): the states of the latest minibatch
    sampled: bool  # True: ``obs`` is a uniform sample of the stored states

    @property
    def dropped(self) -> int:
        """Transitions pushed out by newer ones since the buffer filled."""
        return self.added - self.size


def buffer_view(trainer, max_points: int = MAX_POINTS) -> BufferView:
    """The sample and counts of ``trainer.buffer`` (call it in the trainer's process)."""
    buffer: ReplayBuffer = trainer.buffer
    slots = np.arange(buffer.size)
    sampled = buffer.size > max_points
    if sampled:
        rng = np.random.default_rng(buffer.added)  # its own generator: the run's is untouched
        slots = np.sort(rng.choice(buffer.size, size=max_points, replace=False))
    oldest = buffer.added - buffer.size  # the run's index of the oldest stored transition
    warmup = max(0, min(trainer.config.learning_starts, buffer.added) - oldest)
    return BufferView(
        capacity=buffer.capacity,
        size=buffer.size,
        added=buffer.added,
        warmup=warmup,
        obs=buffer.obs[slots].copy(),
        age=(buffer.pos - 1 - slots) % buffer.capacity,
        reward=buffer.reward[slots].copy(),
        batch_obs=buffer.obs[buffer.last_idx].copy(),
        sampled=sampled,
    )
