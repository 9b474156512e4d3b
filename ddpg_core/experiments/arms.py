"""Train a few variants ("arms") of an algorithm over a few seeds, and say what they did.

Most experiments compare a lesson's default with one change, over the same seeds:
``train_arms`` runs every (arm, seed) with the ordinary ``Trainer`` and evaluation, and
the helpers below turn the runs into the sentences and table rows a ``Result`` shows.

The runs train side by side in the worker processes of ``ddpg_core.pool``, as jobs that
take turns with the class's live trainers; the caller (the web server's process, when a
learner presses "Run the experiment") only waits for them and reports their progress.
"""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from ddpg_core.agents import get_algo
from ddpg_core.evaluation import solve_threshold
from ddpg_core.experiments import Progress
from ddpg_core.pool import RemoteRun, default_pool
from ddpg_core.trainer import Trainer

POLL_S = 0.25  # how often the caller asks the workers how far the runs are


@dataclass(frozen=True)
class Arm:
    """One variant: an algorithm, an optional preset, and config changes."""

    label: str
    algo: str
    changes: dict = field(default_factory=dict)
    preset: str | None = None
    env_id: str = "Pendulum-v1"


@dataclass(frozen=True)
class SeedRun:
    """What one seed of one arm did."""

    seed: int
    steps: int  # env steps trained (fewer than asked when it stopped at its solve)
    solved_step: int | None  # first evaluation that counted as solved (None: never)
    final_return: float  # mean greedy return at the last evaluation
    best_return: float
    diverged: bool
    last_eval: dict = field(default_factory=dict)  # the History's last evaluation row


#: Every (arm, seed) run this process has trained, by everything that decides its numbers.
#: A run is seeded, so the same key gives the same SeedRun: a lesson's default arm, shared
#: by several of its experiments and by every learner of a class on one server, trains once.
_TRAINED: dict[tuple, SeedRun] = {}


@dataclass
class _Flight:
    """A run training for one or more callers: when a class presses the same experiment at
    once, every learner waits for the same runs, trained once. The first caller opens the
    run (``ready`` is set once it has, or failed to)."""

    ready: threading.Event = field(default_factory=threading.Event)
    run: RemoteRun | None = None
    error: Exception | None = None
    waiters: int = 1


_FLIGHTS: dict[tuple, _Flight] = {}  # by the key of _TRAINED
_FLIGHTS_LOCK = threading.Lock()  # the web server runs each session's script in a thread


class ArmRun:
    """One (arm, seed) run as a worker's job (``ddpg_core.pool``): ``Trainer.train`` for
    ``steps``, stopping at a divergence or (with ``stop_when_solved``) at its first solved
    evaluation; ``result`` is then its SeedRun."""

    def __init__(self, arm: Arm, seed: int, steps: int, eval_every: int, eval_episodes: int,
                 stop_when_solved: bool, config: Any) -> None:  # fmt: skip
        self.trainer = Trainer(arm.algo, config, arm.env_id, seed, eval_every=eval_every,
                               eval_episodes=eval_episodes)  # fmt: skip
        self.steps = steps
        self.until_return = solve_threshold(arm.env_id) if stop_when_solved else None
        self.result: SeedRun | None = None

    def run(self, budget_s: float) -> int:
        """Train for about ``budget_s`` seconds, up to the next evaluation; 0 once finished."""
        if self.result is not None:
            return 0
        trainer, before = self.trainer, self.trainer.steps
        if trainer.train(self.steps, until_return=self.until_return, budget_s=budget_s):
            self.result = _seed_run(trainer)
        return max(trainer.steps - before, 1)

    def pause(self) -> None:
        """Nothing to do: an experiment's runs are not paused by a page."""


def arm_snapshot(job: ArmRun, since: Any) -> dict[str, Any]:
    """What the caller needs of a job: its steps so far, and its SeedRun once finished."""
    return {"steps": job.trainer.steps, "result": job.result}


def train_arms(
    arms: Sequence[Arm],
    seeds: Sequence[int],
    steps: int,
    progress: Progress,
    *,
    eval_every: int = 500,
    eval_episodes: int = 5,
    stop_when_solved: bool = False,
) -> dict[str, list[SeedRun]]:
    """Train every arm on every seed for ``steps`` env steps (evaluating every
    ``eval_every``); with ``stop_when_solved`` a run stops at its first solved evaluation.
    A run trained before in this process with the same settings is not trained again, and
    one training now for another caller is waited for, not started twice.
    ``RuntimeError`` (with the worker's message) if a run fails."""
    options = (steps, eval_every, eval_episodes, stop_when_solved)
    wanted = [(arm, seed, (_settings(arm), seed, *options)) for arm in arms for seed in seeds]
    todo = {key: (arm, seed) for arm, seed, key in wanted if key not in _TRAINED}
    runs: dict[tuple, RemoteRun] = {}
    try:
        for key, (arm, seed) in todo.items():
            run = _join(key, arm, seed, options)
            if run is not None:
                runs[key] = run
        names = {key: f"{arm.label}, seed {seed}" for key, (arm, seed) in todo.items()}
        trained_before, total = (len(wanted) - len(runs)) * steps, len(wanted) * steps
        _wait(runs, names, steps, lambda done, now: progress((trained_before + done) / total, now))
    finally:
        for key in runs:
            _leave(key)
    out: dict[str, list[SeedRun]] = {}
    for arm, _, key in wanted:
        out.setdefault(arm.label, []).append(_TRAINED[key])
    progress(1.0, "done")
    return out


def _join(key: tuple, arm: Arm, seed: int, options: tuple) -> RemoteRun | None:
    """The run of ``key`` to wait for: one training now for another caller, or a new one
    (None if it has finished meanwhile: its SeedRun is in ``_TRAINED``)."""
    with _FLIGHTS_LOCK:
        if key in _TRAINED:
            return None
        flight = _FLIGHTS.get(key)
        first = flight is None
        if first:
            flight = _FLIGHTS[key] = _Flight()
        else:
            flight.waiters += 1
    if first:  # opened outside the lock: a worker answers only between its chunks
        try:
            flight.run = _open(arm, seed, options)
        except Exception as err:
            flight.error = err
        finally:
            flight.ready.set()
    flight.ready.wait()
    if flight.run is None:
        _leave(key)
        raise RuntimeError(str(flight.error or "the run could not start")) from flight.error
    return flight.run


def _leave(key: tuple) -> None:
    """Stop waiting for the run of ``key``; the last to leave closes it."""
    with _FLIGHTS_LOCK:
        flight = _FLIGHTS[key]
        flight.waiters -= 1
        if flight.waiters:
            return
        del _FLIGHTS[key]
    if flight.run is not None:
        flight.run.close()


def _open(arm: Arm, seed: int, options: tuple) -> RemoteRun:
    config = get_algo(arm.algo).config(arm.preset, **arm.changes)  # a bad arm fails here
    run = default_pool().open(partial(ArmRun, arm, seed, *options), config, arm_snapshot)
    try:
        run.call("start")
    except BaseException:
        run.close()
        raise
    return run


def _wait(runs: dict[tuple, RemoteRun], names: dict[tuple, str], steps: int,
          progress: Callable[[int, str], None]) -> None:  # fmt: skip
    """Sync every run until each has finished (its SeedRun into ``_TRAINED``), reporting the
    env steps they have done and the runs training now."""
    while True:
        states = {key: run.call("sync", None, True) for key, run in runs.items()}
        failed = [state["error"] for state in states.values() if state["error"]]
        if failed:  # the worker's "Training stopped: <why>"
            raise RuntimeError(failed[0].removeprefix("Training stopped: "))
        results = {key: state["snap"]["result"] for key, state in states.items()}
        finished = {key: result for key, result in results.items() if result is not None}
        _TRAINED.update(finished)
        if len(finished) == len(runs):
            return
        done = sum(steps if key in finished else s["snap"]["steps"] for key, s in states.items())
        now = [names[key] for key, s in states.items() if s["position"] == 0]
        training = f"Training {_and(now)}" if now else "Waiting for a free core"
        progress(done, f"{training} ({len(finished)} of {len(runs)} runs done)")
        time.sleep(POLL_S)


def _settings(arm: Arm) -> tuple:
    """What decides an arm's runs (not its label): algorithm, preset, changes, environment."""
    return (arm.algo, arm.preset, repr(sorted(arm.changes.items())), arm.env_id)


@dataclass(frozen=True)
class Comparison:
    """A lesson's default beside one change, on the same seeds: the runs, in words and rows."""

    base: list[SeedRun]
    changed: list[SeedRun]
    measured: str  # one sentence per arm (solved_sentence)
    rows: tuple[dict, ...]  # one table row per arm (arm_row)


def compare(
    default: Arm, change: Arm, seeds: Sequence[int], steps: int, progress: Progress
) -> Comparison:
    """Train ``default`` and ``change`` on ``seeds``, each run stopping once solved."""
    runs = train_arms([default, change], seeds, steps, progress, stop_when_solved=True)
    base, changed = runs[default.label], runs[change.label]
    measured = (
        f"{solved_sentence(default.label, base, steps)}  \n"
        f"{solved_sentence(change.label, changed, steps)}"
    )
    return Comparison(base, changed, measured, (arm_row(default.label, base),
                                                arm_row(change.label, changed)))  # fmt: skip


def _seed_run(trainer: Trainer) -> SeedRun:
    returns = [e["return_mean"] for e in trainer.history.evals] or [float("nan")]
    solved = trainer.solved_eval()
    return SeedRun(
        trainer.seed, trainer.steps, solved["step"] if solved else None, returns[-1],
        max(returns), trainer.diverged, _last_eval(trainer),
    )  # fmt: skip


def _last_eval(trainer: Trainer) -> dict:
    """The last evaluation row without its wall-clock time: what the seeded run measured."""
    evals = trainer.history.evals
    return {k: v for k, v in evals[-1].items() if k != "wall_s"} if evals else {}


def solved_count(runs: Sequence[SeedRun], by_step: int | None = None) -> int:
    """How many seeds solved (by ``by_step``, if given)."""
    return sum(r.solved_step is not None and (by_step is None or r.solved_step <= by_step)
               for r in runs)  # fmt: skip


def solved_sentence(label: str, runs: Sequence[SeedRun], steps: int) -> str:
    """'τ = 1: 0 of 3 seeds solved in 6,000 steps (best mean return −812).' and the like."""
    k, n = solved_count(runs), len(runs)
    text = f"{label}: {k} of {n} seeds solved"
    if k:
        at = sorted(r.solved_step for r in runs if r.solved_step is not None)
        text += f" (at {_and(f'{s:,}' for s in at)} steps)"
    if k < n:
        best = max(r.best_return for r in runs if r.solved_step is None)
        text += f"; {'the others' if k else 'they'} reached a best mean return of {_num(best)}"
        text += f" in {steps:,} steps"
    diverged = sum(r.diverged for r in runs)
    if diverged:
        text += f"; {diverged} diverged"
    return text + "."


def arm_row(label: str, runs: Sequence[SeedRun]) -> dict:
    """One table row: solved k of K, the median steps to solve, the final mean return."""
    solved = [r.solved_step for r in runs if r.solved_step is not None]
    finals = [r.final_return for r in runs]
    return {
        "variant": label,
        "solved": f"{len(solved)} of {len(runs)}",
        "median steps to solve": f"{statistics.median(solved):,.0f}" if solved else "—",
        "final mean return (median seed)": _num(statistics.median(finals)),
    }


def _num(x: float) -> str:
    """-1234.5 -> '−1,235', with a true minus sign."""
    return f"{x:,.0f}".replace("-", "−")


def _and(items) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
