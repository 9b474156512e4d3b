"""Guided experiments: a question, the learner's prediction, a run, and what it measured.

Each lesson ends with experiments of one shape (``ddpg_core.ui.experiment`` draws them):

1. a question ("What happens to DDPG if the targets are the online networks?");
2. the learner picks one of 3 or 4 ``outcomes`` as a prediction;
3. "Run the experiment" calls ``run(progress)``: it trains or plans with the stated
   ``settings`` and seeds, and reports progress as it goes;
4. "What happened" shows the ``Result``: the measured numbers, which outcome that was
   (decided from the numbers, never assumed), and why, in two or three sentences.

An experiment that lists its seeds (``seeds``: 0..N-1, never chosen after seeing them)
takes others too: ``run(progress, seeds)``. "Run on new seeds" runs it on the next blocks
of N (``new_seeds``: N..2N-1, then 2N..3N-1), the same blocks for every learner; the
trained runs are cached (``arms``), so a server trains each block at most once.

``expected`` is the outcome the settings were chosen to give on every seed they use, and
``why`` explains that outcome; the slow test ``tests/test_experiments.py`` runs every
experiment and checks it. If a run ever measures another outcome, the page says so
above the explanation: ``Result.outcome`` is what counts.

One module per lesson (``bandit_rl.py`` for lesson 1, ``planning.py``, ``dp.py``,
``prediction.py``, ``qlearning.py``, ``dqn.py``, ``pg.py``, ``dpg.py``, ``ddpg.py``, and
``variance.py`` for Compare) lists its experiments in ``EXPERIMENTS``; the registry below
collects them for the Home page's progress.
Nothing here imports Streamlit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ddpg_core.course import KEYS

Progress = Callable[[float, str], None]  # (fraction done in [0, 1], what runs now)
NEW_BLOCKS = 2  # "Run on new seeds": this many blocks of new seeds per experiment, at most


@dataclass(frozen=True)
class Result:
    """What one run of an experiment measured."""

    outcome: int  # index into Experiment.outcomes, decided from the measurements
    measured: str  # the numbers, in a sentence or two ("3 of 3 seeds solved by 2,500 steps")
    why: str  # two or three sentences: why the expected outcome happens
    rows: tuple[dict, ...] = ()  # optional table: one row per arm (or per arm and seed)


@dataclass(frozen=True)
class Experiment:
    """A guided experiment on one lesson. ``key`` is ``<lesson key>.<name>`` (``course``):
    the lesson it is filed under, and the prefix of its widget keys."""

    key: str
    question: str
    outcomes: tuple[str, ...]
    settings: str  # what is run, in one line: algorithm, what changes, seeds, steps
    run: Callable[..., Result]  # run(progress), or run(progress, seeds) if it has seeds
    expected: int  # the outcome these settings give on every seed (checked by a slow test)
    seconds: float = 30.0  # about how long a run takes here, for the button's help
    seeds: tuple[int, ...] = ()  # the seeds it runs on, 0..N-1 (none: it has no seeds)

    def __post_init__(self) -> None:
        if self.lesson not in KEYS:
            raise ValueError(f"{self.key}: the key must start with a lesson's key ({KEYS})")
        if not 3 <= len(self.outcomes) <= 4:
            raise ValueError(f"{self.key}: an experiment offers 3 or 4 outcomes")
        if not 0 <= self.expected < len(self.outcomes):
            raise ValueError(f"{self.key}: expected must index an outcome")
        if self.seeds != tuple(range(len(self.seeds))):
            raise ValueError(f"{self.key}: an experiment's seeds are 0..N-1, never picked")

    def new_seeds(self, block: int) -> tuple[int, ...]:
        """Seeds block ``block`` (1..``NEW_BLOCKS``): the N seeds after ``block`` blocks of N."""
        if not 1 <= block <= NEW_BLOCKS or not self.seeds:
            raise ValueError(f"{self.key}: new seeds come in blocks 1 to {NEW_BLOCKS}")
        n = len(self.seeds)
        return tuple(range(block * n, (block + 1) * n))

    @property
    def lesson(self) -> str:
        """The key of the lesson it belongs to (``course.by_key``)."""
        return self.key.split(".", 1)[0]


def registry() -> dict[str, tuple[Experiment, ...]]:
    """Every lesson's experiments, by lesson key, in course order."""
    from ddpg_core.experiments import (
        bandit_rl,
        ddpg,
        dp,
        dpg,
        dqn,
        pg,
        planning,
        prediction,
        qlearning,
        variance,
    )

    modules = (bandit_rl, planning, dp, prediction, qlearning, dqn, pg, dpg, ddpg, variance)
    out: dict[str, tuple[Experiment, ...]] = {}
    for module in modules:
        for experiment in module.EXPERIMENTS:
            out.setdefault(experiment.lesson, ())
            out[experiment.lesson] += (experiment,)
    return out
