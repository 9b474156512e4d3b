"""Instruments that watch a Trainer: hooks called at named points of its loop.

A page that wants to see inside a run registers the instruments it draws, as classes
(``recipe(..., callbacks=(StateRecorder, Timeline))``), so that a recipe still pickles and
each trainer, the worker's and the page's view alike, builds its own; it reads them back
with ``trainer.callback(Timeline)``. The Trainer knows only these hooks, not what the
instruments keep::

    on_step(trainer)                    after each env step is counted (``trainer.env`` is at
                                        the new state)
    on_episode_end(trainer)             after an episode is logged and the next has begun
    on_evaluate(trainer, row, episode)  after an evaluation row is logged; ``episode`` holds
                                        the physical states of its first greedy episode when
                                        the instrument ``watches_evaluation`` (else None)
    around_update(trainer, update)      before each learning step: the ``update(batch) ->
                                        stats`` to make, for the instrument to wrap (or
                                        return as it is)

The instruments: ``StateRecorder`` and ``NoiseTrace`` (below: the training episodes'
states, for replays; the exploration noise, for its chart),
``instruments.timeline.Timeline`` (the agent at its evaluations) and
``instruments.update.UpdateTracer`` (one update's numbers, when the page asks).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ddpg_core.envs import physical_state

if TYPE_CHECKING:
    from ddpg_core.trainer import Trainer

NOISE_TRACE_LEN = 1_000  # steps of exploration noise a NoiseTrace keeps
Update = Callable[[Any], dict[str, float]]  # agent.update: a minibatch in, its stats out


class Callback:
    """An instrument of a Trainer: every hook does nothing unless overridden."""

    watches_evaluation: ClassVar[bool] = False  # on_evaluate wants the greedy episode's states

    def on_step(self, trainer: Trainer) -> None:
        """After each env step is counted."""

    def on_episode_end(self, trainer: Trainer) -> None:
        """After an episode is logged and the next has begun."""

    def on_evaluate(self, trainer: Trainer, row: dict[str, Any], episode: list | None) -> None:
        """After an evaluation row is logged."""

    def around_update(self, trainer: Trainer, update: Update) -> Update:
        """The learning step about to be made, wrapped or as it is."""
        return update


class NoiseTrace(Callback):
    """The exploration noise the agent added to the first action dimension, as (step,
    noise), for the latest ``NOISE_TRACE_LEN`` steps that acted with it (after the warm-up,
    for agents that add noise)."""

    def __init__(self) -> None:
        self.points: deque[tuple[int, float]] = deque(maxlen=NOISE_TRACE_LEN)

    def on_step(self, trainer: Trainer) -> None:
        noise = trainer.agent.last_noise
        if noise is not None and trainer.steps > trainer.config.learning_starts:
            self.points.append((trainer.steps, float(noise[0])))


class StateRecorder(Callback):
    """The physical states of the training episode under way and of the last finished one
    (the replays of lessons 2 and 9)."""

    def __init__(self) -> None:
        self.episode_states: list[np.ndarray] = []
        self.last_episode_states: list[np.ndarray] = []

    def on_step(self, trainer: Trainer) -> None:
        self.episode_states.append(physical_state(trainer.env))

    def on_episode_end(self, trainer: Trainer) -> None:
        self.last_episode_states, self.episode_states = self.episode_states, []
