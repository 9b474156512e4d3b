"""Train a few variants ("arms") of an algorithm over a few seeds, and say what they did.

Most experiments compare a lesson's default with one change, over the same seeds:
``train_arms`` runs every (arm, seed), DDPG's and DPG's arms on the batched engine
(``ArmBatch``) and the other algorithms' with the ordinary ``Trainer`` (``ArmRun``), both
evaluating as the Trainer does, and the helpers below turn the runs into the sentences and
table rows a ``Result`` shows.

The runs train side by side in the worker processes of ``ddpg_core.serve.pool``, as jobs that
take turns with the class's live trainers; the caller (the web server's process, when a
learner presses "Run the experiment") only waits for them and reports their progress.
"""

from __future__ import annotations

import math
import statistics
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from ddpg_core.agents import get_algo
from ddpg_core.batched import MAX_BATCH, AgentRun, BatchedDDPG, stacks
from ddpg_core.config import ConfigError
from ddpg_core.evaluation import first_solved, solve_threshold
from ddpg_core.experiments import Progress
from ddpg_core.serve.pool import RemoteRun, Sync, default_pool, follow
from ddpg_core.stats import iqm_estimate
from ddpg_core.trainer import Trainer

POLL_S = 0.25  # how often the caller asks the workers how far the runs are (at most)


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
    returns: tuple[tuple[int, float], ...] = ()  # (step, mean greedy return) per evaluation

    def held(self, line: float) -> tuple[int, int]:
        """Of the evaluations after its first solved one, how many stayed at or above
        ``line``, of how many: (0, 0) if it never solved or nothing came after. A run that
        stopped at its solve has nothing after it: only a fixed budget shows what follows.
        A run that diverged after solving counts its divergence as one more evaluation
        that did not stay solved (it has none after it)."""
        if self.solved_step is None:
            return 0, 0
        after = [r for step, r in self.returns if step > self.solved_step]
        return sum(r >= line for r in after), len(after) + self.diverged


#: Every (arm, seed) run this process has trained, by everything that decides its numbers
#: (``_keys``). A run is seeded, so the same key gives the same SeedRun: a lesson's default
#: arm, shared by several of its experiments and by every learner of a class on one
#: server, trains once.
_TRAINED: dict[tuple, SeedRun] = {}
Member = tuple[Arm, int]  # an (arm, seed) run


@dataclass
class _Flight:
    """One worker job training runs (``keys``, of ``_TRAINED``) for one or more callers:
    when a class presses the same experiment at once, every learner waits for the same
    runs, trained once. The first caller opens the job (``ready`` is set once it has, or
    failed to)."""

    keys: list[tuple]
    name: str = ""  # its runs, by arm and seed ("τ = 1, seeds 0, 1 and 2")
    ready: threading.Event = field(default_factory=threading.Event)
    run: RemoteRun | None = None
    stopped: Future | None = None  # resolves once its job has stopped (``start_and_wait``)
    error: Exception | None = None
    waiters: int = 1


_FLIGHTS: dict[tuple, _Flight] = {}  # each key of _TRAINED being trained, to its flight
_FLIGHTS_LOCK = threading.Lock()  # the web server runs each session's script in a thread


class ArmRun:
    """One (arm, seed) run as a worker's job (``ddpg_core.serve.pool``): ``Trainer.train`` for
    ``steps``, stopping at a divergence or (with ``stop_when_solved``) at its first solved
    evaluation; ``results`` is then its SeedRun, alone in a list."""

    def __init__(self, arm: Arm, seed: int, steps: int, eval_every: int, eval_episodes: int,
                 stop_when_solved: bool, config: Any) -> None:  # fmt: skip
        self.trainer = Trainer(arm.algo, config, arm.env_id, seed, eval_every=eval_every,
                               eval_episodes=eval_episodes)  # fmt: skip
        self.steps = steps
        self.until_return = solve_threshold(arm.env_id) if stop_when_solved else None
        self.results: list[SeedRun] | None = None

    @property
    def progress(self) -> list[int]:
        """The env steps trained so far."""
        return [self.trainer.steps]

    def run(self, budget_s: float) -> int:
        """Train for about ``budget_s`` seconds, up to the next evaluation; 0 once finished."""
        if self.results is not None:
            return 0
        trainer, before = self.trainer, self.trainer.steps
        if trainer.train(self.steps, until_return=self.until_return, budget_s=budget_s):
            evals = trainer.history.evals
            self.results = [_seed_run(trainer.seed, trainer.steps, evals, trainer.solved_eval(),
                                      trainer.diverged)]  # fmt: skip
        return max(trainer.steps - before, 1)

    def pause(self) -> None:
        """Nothing to do: an experiment's runs are not paused by a page."""


class ArmBatch:
    """One DDPG or DPG arm's seeds (``_keys``) as one job of the batched engine
    (``ddpg_core.batched``, one ``BatchedDDPG``): the same SeedRuns as ``ArmRun``'s, one
    per member. With ``stop_when_solved`` a run ends at its first solved evaluation,
    while the engine trains on until every agent has solved or diverged: a run is what its
    agent did up to its end, so what the agent does after changes nothing."""

    def __init__(self, members: Sequence[Member], steps: int, eval_every: int,
                 eval_episodes: int, stop_when_solved: bool, configs: list) -> None:  # fmt: skip
        self.env_id = members[0][0].env_id
        self.engine = BatchedDDPG(configs, [seed for _, seed in members], self.env_id,
                                  eval_every=eval_every, eval_episodes=eval_episodes,
                                  max_steps=steps)  # fmt: skip
        self.steps, self.stop = steps, stop_when_solved
        self.results: list[SeedRun] | None = None

    @property
    def progress(self) -> list[int]:
        """Each member's env steps so far (all of them, once its run has ended)."""
        return [self.steps if self._end(run) else self.engine.steps for run in self.engine.runs]

    def run(self, budget_s: float) -> int:
        """Train every agent for about ``budget_s`` seconds, up to the next evaluation; 0 once
        every run has ended."""
        if self.results is not None:
            return 0
        engine, before = self.engine, self.engine.steps
        ended = all(self._end(run) for run in engine.runs)
        to_eval = engine.eval_every - engine.steps % engine.eval_every
        left = 0 if ended or engine.evaluating else min(self.steps - engine.steps, to_eval)
        engine.run(left, time.perf_counter() + budget_s)
        if not engine.evaluating and (ended or engine.steps >= self.steps):
            self.results = [self._seed_run(run) for run in engine.runs]
        return max(engine.steps - before, 1)

    def _end(self, run: AgentRun) -> int | None:
        """The step where agent ``run``'s run ended: its divergence, or its first solved
        evaluation (with ``stop_when_solved``); None while it goes on."""
        solved = first_solved(run.evals, self.env_id) if self.stop else None
        return solved["step"] if solved else run.diverged_at

    def _seed_run(self, run: AgentRun) -> SeedRun:
        end = self._end(run)
        evals = [e for e in run.evals if end is None or e["step"] <= end]
        diverged = run.diverged_at is not None and end == run.diverged_at
        return _seed_run(run.seed, end or self.steps, evals, first_solved(evals, self.env_id),
                         diverged)  # fmt: skip

    def pause(self) -> None:
        """Nothing to do: an experiment's runs are not paused by a page."""


def arm_snapshot(job: ArmRun | ArmBatch, since: Any) -> dict[str, Any]:
    """What the caller needs of a job: each member's steps so far, and its SeedRuns once
    finished."""
    return {"steps": job.progress, "results": job.results}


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
    A DDPG or DPG arm (``BATCHED``) trains its seeds as one batch, one job (``_keys``);
    every other run as a job of its own; the jobs train side by side in the pool. A run
    trained before in this process with the same settings is not trained again, and one
    training now for another caller is waited for, not started twice. ``RuntimeError``
    (with the worker's message) if a run fails."""
    options = (steps, eval_every, eval_episodes, stop_when_solved)
    try:
        wanted = [(arm, seed, key) for arm in arms for seed, key in _keys(arm, seeds, options)]
    except ConfigError as err:  # a bad arm
        raise RuntimeError(str(err)) from err
    todo = {key: (arm, seed) for arm, seed, key in wanted if key not in _TRAINED}
    flights: list[_Flight] = []
    try:
        for keys in _jobs(todo):
            joined, new = _enter(keys)
            flights += joined if new is None else [*joined, new]
            if new is not None:  # opened outside the lock: a worker answers between chunks
                members = [todo[key] for key in new.keys]
                new.name = _names(members)
                _open(new, members, options)
        for flight in flights:
            flight.ready.wait()
            if flight.run is None:
                why = str(flight.error or "the run could not start")
                raise RuntimeError(why) from flight.error
        keys, total = [key for *_, key in wanted], len(wanted) * steps
        _wait(flights, keys, steps, lambda done, now: progress(done / total, now))
    finally:
        for flight in flights:
            _leave(flight)
    out: dict[str, list[SeedRun]] = {}
    for arm, _, key in wanted:
        out.setdefault(arm.label, []).append(_TRAINED[key])
    progress(1.0, "done")
    return out


def _keys(arm: Arm, seeds: Sequence[int], options: tuple) -> list[tuple[int, tuple]]:
    """Each seed's key in ``_TRAINED``: everything that decides its numbers. A batched arm's
    runs train as one batch of its seeds (``MAX_BATCH`` at a time), and a run's numbers
    depend on its batch (MKL rounds small batched products by their place in the batch), so
    the key holds the batch's seeds: the same arm on the same seeds, in any experiment, is
    the same batch and the same numbers."""
    settings = _settings(arm)
    if not _batched(arm):
        return [(seed, (settings, seed, *options, ())) for seed in seeds]
    batches = [tuple(seeds[i : i + MAX_BATCH]) for i in range(0, len(seeds), MAX_BATCH)]
    return [(seed, (settings, seed, *options, batch)) for batch in batches for seed in batch]


def _jobs(todo: dict[tuple, Member]) -> list[list[tuple]]:
    """The keys of ``todo`` each job trains: a batch of one batched arm's seeds (``_keys``),
    or any other run alone."""
    groups: dict[tuple, list[tuple]] = {}
    for key in todo:
        groups.setdefault((key[0], key[-1]) if key[-1] else key, []).append(key)
    return list(groups.values())


#: Algorithms the batched engine trains: DDPG, and lesson 8's DPG, which is DDPG's agent
#: with its stabilisers off (``agents/dpg.py``).
BATCHED = ("ddpg", "dpg")


def _batched(arm: Arm) -> bool:
    """Whether ``arm``'s runs train on the batched engine (a bad arm's config fails here)."""
    return arm.algo in BATCHED and stacks(_config(arm))


def _enter(keys: list[tuple]) -> tuple[list[_Flight], _Flight | None]:
    """Wait for ``keys``: the flights already training some of them, joined, and a new
    flight for the others (None if there are none), for the caller to open."""
    with _FLIGHTS_LOCK:
        keys = [key for key in keys if key not in _TRAINED]
        joined = list({id(f): f for key in keys if (f := _FLIGHTS.get(key))}.values())
        for flight in joined:
            flight.waiters += 1
        rest = [key for key in keys if key not in _FLIGHTS]
        new = _Flight(rest) if rest else None
        _FLIGHTS.update(dict.fromkeys(rest, new))
    return joined, new


def _leave(flight: _Flight) -> None:
    """Stop waiting for ``flight``; the last to leave closes its job."""
    with _FLIGHTS_LOCK:
        flight.waiters -= 1
        if flight.waiters:
            return
        for key in flight.keys:
            del _FLIGHTS[key]
    if flight.run is not None:
        flight.run.close()


def _open(flight: _Flight, members: list[Member], options: tuple) -> None:
    """Start ``flight``'s job in a worker: ``ArmBatch`` for a batch, else ``ArmRun``."""
    try:
        configs = [_config(arm) for arm, _ in members]
        if _batched(members[0][0]):
            build, config = partial(ArmBatch, members, *options), configs
        else:
            build, config = partial(ArmRun, *members[0], *options), configs[0]
        flight.run = default_pool().open(build, config, arm_snapshot)
        flight.stopped = flight.run.start_and_wait()
    except BaseException as err:
        flight.error = err
        if flight.run is not None:
            flight.run.close()
            flight.run = None
        if not isinstance(err, Exception):
            raise  # an interrupt: those who joined are told "the run could not start"
    finally:
        flight.ready.set()


def _config(arm: Arm) -> Any:
    return get_algo(arm.algo).config(arm.preset, **arm.changes)


def _wait(flights: list[_Flight], wanted: list[tuple], steps: int,
          progress: Callable[[int, str], None]) -> None:  # fmt: skip
    """Follow every job to its end (its SeedRuns into ``_TRAINED``), reporting the env steps
    done of the ``wanted`` runs, and the runs training now, every ``POLL_S`` or as soon as
    a job stops."""

    def report(states: list[Sync]) -> None:
        counts = _take(flights, states)
        done = sum(steps if key in _TRAINED else counts.get(key, 0) for key in wanted)
        running = [
            (f, s) for f, s in zip(flights, states, strict=True) if s.snap["results"] is None
        ]
        now = [flight.name for flight, state in running if state.position == 0]
        training = f"Training {'; '.join(now)}" if now else "Waiting for a free core"
        progress(done, f"{training} ({len(flights) - len(running)} of {len(flights)} jobs done)")

    _take(flights, follow([f.run for f in flights], [f.stopped for f in flights], report, POLL_S))
    if any(key not in _TRAINED for key in wanted):  # a job stopped, yet gave no results
        raise RuntimeError("a run stopped without its results; run the experiment again")


def _take(flights: list[_Flight], states: list[Sync]) -> dict[tuple, int]:
    """The results of the jobs that have finished, into ``_TRAINED``; every run's env steps."""
    counts: dict[tuple, int] = {}
    for flight, state in zip(flights, states, strict=True):
        if state.snap["results"] is not None:
            _TRAINED.update(zip(flight.keys, state.snap["results"], strict=True))
        counts.update(zip(flight.keys, state.snap["steps"], strict=True))
    return counts


def _names(members: list[Member]) -> str:
    """'τ = 1, seeds 0, 1 and 2': runs, by arm."""
    seeds: dict[str, list[str]] = {}
    for arm, seed in members:
        seeds.setdefault(arm.label, []).append(str(seed))
    return "; ".join(f"{label}, seed{'s' if len(s) > 1 else ''} {_and(s)}"
                     for label, s in seeds.items())  # fmt: skip


def _settings(arm: Arm) -> tuple:
    """What decides an arm's runs (not its label): algorithm, preset, changes, environment."""
    return (arm.algo, arm.preset, repr(sorted(arm.changes.items())), arm.env_id)


@dataclass(frozen=True)
class Sweep:
    """A lesson's default beside one or more changes, on the same seeds, each run trained
    for the whole budget (no stop at its first solve), so what follows a solve shows."""

    runs: dict[str, list[SeedRun]]  # by arm label, the default's first
    measured: str  # one sentence per arm (stability_sentence)
    rows: tuple[dict, ...]  # one table row per arm and seed (stability_rows)


def sweep(default: Arm, changes: Sequence[Arm], seeds: Sequence[int], steps: int,
          progress: Progress) -> Sweep:  # fmt: skip
    """Train ``default`` and every change on ``seeds`` for ``steps`` env steps each, and say
    per arm how many seeds solved, whether they stayed solved, and where they ended."""
    arms = (default, *changes)
    runs = train_arms(arms, seeds, steps, progress)
    line = solve_threshold(default.env_id)
    measured = "  \n".join(stability_sentence(a.label, runs[a.label], steps, line) for a in arms)
    rows = tuple(row for a in arms for row in stability_rows(a.label, runs[a.label], line))
    return Sweep(runs, measured, rows)


def stability_sentence(label: str, runs: Sequence[SeedRun], steps: int, line: float) -> str:
    """'τ = 1: 2 of 10 seeds solved within 6,000 steps (at 4,500 and 5,500); of the
    evaluations after each one's first solve, 3 of 4 stayed at or above −200; last
    evaluation, IQM −612 [−800 to −400].' and the like (a run that diverged before its
    first evaluation has no last return, and is left out of the IQM)."""
    solved = sorted(r.solved_step for r in runs if r.solved_step is not None)
    text = f"{label}: {len(solved)} of {len(runs)} seeds solved within {steps:,} steps"
    if solved:
        median = f"median {statistics.median(solved):,.0f}"
        at = _and([f"{s:,}" for s in solved]) if len(solved) <= 3 else (
            f"{solved[0]:,} to {solved[-1]:,}, {median}")  # fmt: skip
        text += f" (at {at})"
        held, after = (sum(x) for x in zip(*(r.held(line) for r in runs), strict=True))
        if after:
            text += (f"; of the evaluations after each one's first solve, {held} of {after} "
                     f"stayed at or above {_num(line)}")  # fmt: skip
    diverged = sum(r.diverged for r in runs)
    if diverged:
        text += f"; {diverged} diverged"
    finals = [r.final_return for r in runs if not math.isnan(r.final_return)]
    if not finals:
        return f"{text}; no evaluation."
    last = iqm_estimate(finals)
    interval = f" [{_num(last.low)} to {_num(last.high)}]" if last.low is not None else ""
    return f"{text}; last evaluation, IQM {_num(last.value)}{interval}."


def stability_rows(label: str, runs: Sequence[SeedRun], line: float) -> list[dict]:
    """One table row per seed: its first solve, how many evaluations after it stayed
    solved, and its last return."""
    rows = []
    for r in runs:
        held, after = r.held(line)
        rows.append({
            "variant": label, "seed": r.seed,
            "first solved at": f"{r.solved_step:,}" if r.solved_step is not None else "—",
            "stayed solved after it": f"{held} of {after}" if after else "—",
            "last return": _num(r.final_return) + (" (diverged)" if r.diverged else ""),
        })  # fmt: skip
    return rows


def _seed_run(seed: int, steps: int, evals: list[dict], solved: dict | None,
              diverged: bool) -> SeedRun:  # fmt: skip
    """A run's SeedRun from its evaluations (the last one without its wall-clock time:
    what the seeded run measured)."""
    returns = [e["return_mean"] for e in evals] or [float("nan")]
    last = {k: v for k, v in evals[-1].items() if k != "wall_s"} if evals else {}
    curve = tuple((e["step"], e["return_mean"]) for e in evals)
    return SeedRun(seed, steps, solved["step"] if solved else None, returns[-1], max(returns),
                   diverged, last, curve)  # fmt: skip


def outcome(base: Sequence[SeedRun], changed: Sequence[SeedRun], steps: int) -> int:
    """What a change did, as the experiments' three outcomes: 0, every seed of ``changed``
    solved with a median solve step within twice ``base``'s; 1, some seeds only, or much
    more slowly; 2, no seed within ``steps``. A seed that did not solve counts as ``steps``
    in a median."""
    k = solved_count(changed)
    if k == 0:
        return 2

    def median(runs: Sequence[SeedRun]) -> float:
        return statistics.median(r.solved_step or steps for r in runs)

    return 1 if k < len(changed) or median(changed) > 2 * median(base) else 0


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
