"""What every agent and every agent config offers the trainer, the app and the command line.

An algorithm is a config dataclass and an agent class (one file each in this package).
The ``Trainer`` drives any agent through the methods of ``Agent`` alone:

    agent.start_episode()                       # at every env.reset()
    action = agent.act(obs, explore=True)       # one action, with exploration
    stats = agent.update(batch)                 # one learning step on a minibatch
    agent.act_batch(obs), agent.q_values(obs, actions)   # greedy evaluation, the critic's view

What an algorithm does not have, it says through the same interface: ``last_noise`` is
None for an agent that explores without additive noise (epsilon-greedy), ``epsilon`` is
None for one that has no epsilon, ``target_distance()`` is None without target networks.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar, Protocol

import gymnasium as gym
import numpy as np

from ddpg_core.buffers import Batch


class AgentConfig(Protocol):
    """The fields of a config (a frozen dataclass) that the trainer reads.

    ``LIVE`` names the fields a learner may change while training runs; changing any other
    field builds a new agent (``config.structural_changes``).
    """

    LIVE: ClassVar[tuple[str, ...]]
    gamma: float  # discount factor
    replay: bool  # learn from random minibatches of a replay buffer (False: the last step)
    buffer_size: int  # replay capacity
    batch_size: int  # transitions per update
    learning_starts: int  # env steps of uniform random actions before learning begins
    updates_per_step: int  # learning steps after each env step


class Agent(abc.ABC):
    """An agent that acts in an environment and learns from batches of its transitions."""

    config_cls: ClassVar[type]
    config: Any  # an instance of ``config_cls``

    #: The additive exploration noise of the latest exploring action (None: none is added).
    last_noise: np.ndarray | None = None
    #: The current epsilon of epsilon-greedy exploration (None: the agent has none).
    epsilon: float | None = None
    #: The entries of ``state_dict`` that are optimiser state (a page's view skips them).
    OPTIMISERS: ClassVar[tuple[str, ...]] = ()
    #: What a page reads of an agent besides its ``state_dict`` (copied to a page's view).
    SHOWN: ClassVar[tuple[str, ...]] = ("epsilon", "last_noise")

    @abc.abstractmethod
    def __init__(self, config: Any, obs_space: gym.Space, act_space: gym.Space, seed: int):
        """Build networks (or tables) for these spaces; every random draw comes from ``seed``."""

    def start_episode(self) -> None:  # noqa: B027 - most agents keep nothing per episode
        """Called at every env.reset(): reset any per-episode exploration state."""

    @abc.abstractmethod
    def act(self, obs: np.ndarray, explore: bool) -> Any:
        """One action for one observation; ``explore`` adds the algorithm's exploration."""

    @abc.abstractmethod
    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions for a batch of observations (evaluation)."""

    @abc.abstractmethod
    def q_values(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """The agent's estimate Q(s, a) for a batch of states and actions."""

    @abc.abstractmethod
    def update(self, batch: Batch) -> dict[str, float]:
        """One learning step. Returns its statistics by name: ``q_mean``, and
        ``critic_loss`` and ``actor_loss`` (actor-critics) or ``td_loss`` (value-based)."""

    @abc.abstractmethod
    def configure(self, config: Any) -> None:
        """Apply a config that differs from the current one only in ``LIVE`` fields."""

    def target_distance(self) -> float | None:
        """||theta - theta'||: how far the target networks trail (None: there are none)."""
        return None

    @abc.abstractmethod
    def state_dict(self) -> dict:
        """Weights, optimiser state and counters, as tensors and plain values (checkpoints)."""

    @abc.abstractmethod
    def load_state_dict(self, state: dict) -> None:
        """Restore what ``state_dict`` returned (entries left out keep their values)."""

    def drawing_state(self) -> dict[str, Any]:
        """What a page needs to draw this agent elsewhere (``ddpg_core.serve.snapshot``): the
        ``state_dict`` without optimiser state, and the ``SHOWN`` attributes."""
        weights = {k: v for k, v in self.state_dict().items() if k not in self.OPTIMISERS}
        return {"weights": weights, "shown": {name: getattr(self, name) for name in self.SHOWN}}

    def load_drawing_state(self, state: dict[str, Any]) -> None:
        """Take on what ``drawing_state`` returned."""
        self.load_state_dict(state["weights"])
        for name, value in state["shown"].items():
            setattr(self, name, value)
