"""The agent's past: a bounded set of snapshots taken at its evaluations.

A Timeline is a Trainer's instrument (``ddpg_core.callbacks``: ``Trainer(...,
callbacks=(Timeline,))``): at every evaluation it adds the online networks' weights (the
targets are left out: the lessons' maps draw the online actor and critic) and the greedy
episode from the first evaluation start. At most
``MAX_SNAPSHOTS`` are kept, and fewer where that many would take more than ``MAX_BYTES``
(large networks): when one more would not fit, every other one goes, so the kept
snapshots stay evenly spaced (every ``every``-th evaluation) as training goes on, plus the
newest. ``nbytes`` says what they take (in the trainer's process, and as much again in the
page's view).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import torch

from ddpg_core.callbacks import Callback

if TYPE_CHECKING:
    from ddpg_core.trainer import Trainer

MAX_SNAPSHOTS = 50
MAX_BYTES = 16_000_000  # per run, on each side: the paper's 400-300 networks fit 16 snapshots


@dataclass
class AgentSnapshot:
    """The agent at one evaluation: its networks and its greedy episode."""

    step: int  # env steps done
    index: int  # which evaluation (0: the first)
    weights: dict[str, Any]  # a partial ``state_dict``: the online networks and counters
    episode: list[np.ndarray]  # physical states of the greedy episode from eval start 0
    eval_return: float  # the evaluation's mean greedy return

    @property
    def nbytes(self) -> int:
        tensors = [t for v in self.weights.values() if isinstance(v, dict) for t in v.values()
                   if isinstance(t, torch.Tensor)]  # fmt: skip
        return sum(t.numel() * t.element_size() for t in tensors) + sum(
            s.nbytes for s in self.episode
        )


def online_weights(agent) -> dict[str, Any]:
    """A copy of the agent's drawing state without its target networks (a network's
    tensors cloned; other entries, such as TD3's counters, as they are)."""
    weights = agent.drawing_state()["weights"]
    return {
        name: {k: _copied(v) for k, v in value.items()} if isinstance(value, dict) else value
        for name, value in weights.items()
        if not name.endswith("_targ")
    }


def _copied(value: Any) -> Any:
    return value.detach().clone() if isinstance(value, torch.Tensor) else value


@dataclass
class Timeline(Callback):
    """Snapshots evenly spaced over the run so far (at most ``limit``), and the newest."""

    watches_evaluation: ClassVar[bool] = True
    limit: int = MAX_SNAPSHOTS
    every: int = 1  # kept: the evaluations whose index is a multiple of this
    snapshots: list[AgentSnapshot] = field(default_factory=list)

    def on_evaluate(self, trainer: Trainer, row: dict[str, Any], episode: list | None) -> None:
        """The agent as it is at this evaluation, with its first greedy episode."""
        index = len(trainer.history.evals) - 1
        weights = online_weights(trainer.agent)
        self.add(AgentSnapshot(trainer.steps, index, weights, episode, row["return_mean"]))

    def add(self, snapshot: AgentSnapshot) -> None:
        if not self.snapshots:  # the networks' size is known now
            self.limit = min(self.limit, max(4, MAX_BYTES // max(1, snapshot.nbytes)))
        if self.snapshots and self.snapshots[-1].index % self.every:
            self.snapshots.pop()  # the previous newest, off the even spacing
        self.snapshots.append(snapshot)
        if len(self.snapshots) > self.limit:
            self.every *= 2
            self.snapshots = [
                s for s in self.snapshots if s.index % self.every == 0 or s is snapshot
            ]

    @property
    def steps(self) -> list[int]:
        return [s.step for s in self.snapshots]

    @property
    def nbytes(self) -> int:
        return sum(s.nbytes for s in self.snapshots)

    def at(self, step: int) -> AgentSnapshot:
        """The snapshot taken at ``step`` (or the latest before it)."""
        earlier = [s for s in self.snapshots if s.step <= step]
        return earlier[-1] if earlier else self.snapshots[0]
