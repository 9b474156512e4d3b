"""A live Trainer as a worker's job, its progress as compact deltas, and the page's view
that draws them.

**The job.** In a worker process (``ddpg_core.serve.pool``) a page's Trainer is wrapped in a
``TrainerJob``, which holds what the buttons mean: Train trains until ``max_steps`` (the
server's cap on one agent, ``MAX_STEPS``); Step trains ``n`` more steps, in the same fair
turns as Train; on a page that reads one update's numbers (its trainer keeps an
``UpdateTracer``) Step's last step is traced, and Pause takes one more traced step. The page
reaches it through these module functions, each ``pool``'s ``apply`` of a picklable
function: ``set_steps``, ``configure``, ``checkpoint_file``, and ``on_trainer(fn)`` for
any ``fn(trainer, ...)`` of the instruments. ``job(build)`` turns a Trainer recipe into
the job's recipe.

**The view and its deltas.** The page draws a ``TrainerView``: what it reads of the
trainer and nothing more (the History, the counters, the config, the agent's networks, one
env for scenes, the instruments it registered). Each redraw asks for what changed since
the view's ``mark`` and applies it::

    snap = job_snapshot(job, mark(view))    # in the training process
    apply(view, snap)                       # in the page's process

A snapshot holds the new tail of the History (episodes, evaluations, metric rows) and of
the noise trace, the counters, the current observation and physical state, the last
episode's states, and the agent's weights without optimiser state (only when it learned
since the mark), and the latest traced update (the trainer's ``UpdateTracer``) when it is
new, and the timeline's new snapshots with the steps it keeps (the trainer's
``Timeline``). The view then reads as the trainer does: same History, same counters,
same network outputs. The replay buffer, the evaluation envs, the optimisers' state and
the random generators stay with the trainer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from ddpg_core.callbacks import NoiseTrace, StateRecorder
from ddpg_core.checkpoint import checkpoint_bytes
from ddpg_core.envs import physical_state, set_physical_state
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer, can_trace, last_update
from ddpg_core.trainer import RunState, Trainer

Mark = dict[str, Any]
Snapshot = dict[str, Any]
MAX_STEPS = 1_000_000  # env steps one live agent trains on the class server, at most


class TrainerView(RunState):
    """A page's view of a live trainer, made from the Trainer that the job's recipe builds
    (so a fresh view is the worker's run at step 0, to the weight): it keeps what the page
    reads, and the rest (the replay buffer, the evaluation envs, the generators) is left to
    be collected. A fresh one holds a seventh to a sixteenth of a fresh Trainer's memory
    on the lessons with replay (``bench/page_views.py``; BENCHMARKS.md, "Page views")."""

    def __init__(self, trainer: Trainer) -> None:
        self.algo, self.env_id, self.seed = trainer.algo, trainer.env_id, trainer.seed
        self.config = trainer.config  # the agent's; a knob still pending is applied below
        self.eval_every, self.eval_episodes = trainer.eval_every, trainer.eval_episodes
        self.log_every, self.callback_kinds = trainer.log_every, trainer.callback_kinds
        self.agent, self.env, self.history = trainer.agent, trainer.env, trainer.history
        self.callbacks = trainer.callbacks
        self.steps, self.updates, self.wall_s = trainer.steps, trainer.updates, trainer.wall_s
        self.obs, self.ep_return, self.ep_len = trainer.obs, trainer.ep_return, trainer.ep_len
        self.configure(trainer.next_config)

    def elapsed_s(self) -> float:
        """Seconds the trainer had trained at the last sync."""
        return self.wall_s


class TrainerJob:
    """A Trainer as a worker's job: Train up to ``max_steps``, or Step to a target."""

    def __init__(self, trainer: Trainer, max_steps: int = MAX_STEPS) -> None:
        self.trainer, self.max_steps = trainer, max_steps
        self.until: int | None = None  # a Step's target (env steps), while one runs

    def run(self, budget_s: float) -> int:
        """Train for about ``budget_s`` seconds towards the Step's target or the cap; 0
        once there (or diverged): the pool then stops the run."""
        trainer = self.trainer
        end = self.max_steps if self.until is None else min(self.until, self.max_steps)
        left = end - trainer.steps
        if left <= 0 or trainer.diverged:
            self.until = None
            return 0
        tracer = trainer.callback(UpdateTracer)
        if self.until is None or tracer is None:
            return trainer.run(steps=left, budget_s=budget_s)
        if left > 1:  # a Step: the steps before its last, in fair turns
            return trainer.run(steps=left - 1, budget_s=budget_s)
        with tracer.recording():  # ... and its last, traced
            return trainer.run(steps=1)

    def pause(self) -> None:
        """Pause. A page that reads one update's numbers then, once learning has begun,
        takes one more env step whose update is traced, so a paused run shows its last
        update's numbers."""
        self.until = None
        trainer, tracer = self.trainer, self.trainer.callback(UpdateTracer)
        learning = trainer.steps >= trainer.config.learning_starts and not trainer.diverged
        if tracer and learning and can_trace(trainer.agent):
            with tracer.recording():
                trainer.run(steps=1)


def job(build: Callable[[Any], Trainer]) -> Callable[[Any], TrainerJob]:
    """The recipe of the job around ``build(config)``'s Trainer, up to ``MAX_STEPS`` as it
    is now (it pickles, as ``build`` does)."""
    return partial(_make_job, build, MAX_STEPS)


def _make_job(build: Callable[[Any], Trainer], max_steps: int, config: Any) -> TrainerJob:
    return TrainerJob(build(config), max_steps)


def set_steps(job: TrainerJob, steps: int) -> None:
    """Step: the next ``start`` trains ``steps`` more env steps (at most to the cap)."""
    job.until = job.trainer.steps + steps


def configure(job: TrainerJob, config: Any) -> bool:
    """Live knobs for the next chunk (``Trainer.set_config``); True once handed over."""
    job.trainer.set_config(config)
    return True


def checkpoint_file(job: TrainerJob) -> bytes:
    """The trainer's checkpoint file, optimiser state included."""
    return checkpoint_bytes(job.trainer)


def on_trainer(job: TrainerJob, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(trainer, *args)`` on the job's trainer (the instruments' functions)."""
    return fn(job.trainer, *args)


def job_snapshot(job: TrainerJob, since: Mark) -> Snapshot:
    """``snapshot`` of the job's trainer: the pool's ``snapshot_fn`` for a live trainer."""
    return snapshot(job.trainer, since)


def _noise(trainer: RunState) -> Sequence[tuple[int, float]]:
    """The points of the trainer's noise trace (none if its page keeps none)."""
    trace = trainer.callback(NoiseTrace)
    return trace.points if trace else ()


def mark(trainer: RunState) -> Mark:
    """What a view already holds: lengths of the History's lists, steps and updates."""
    history = trainer.history
    return {
        "episodes": len(history.episodes),
        "evals": len(history.evals),
        "metrics": {key: len(values) for key, values in history.metrics.items()},
        "noise_step": points[-1][0] if (points := _noise(trainer)) else -1,
        "steps": trainer.steps,
        "updates": trainer.updates,
        "recorded": record.update if (record := last_update(trainer)) else 0,
        "timeline": timeline.steps if (timeline := trainer.callback(Timeline)) else [],
    }


def snapshot(trainer: Trainer, since: Mark) -> Snapshot:
    """What changed in ``trainer`` since ``since`` (a view's ``mark``)."""
    history = trainer.history
    snap: Snapshot = {
        "steps": trainer.steps,
        "updates": trainer.updates,
        "wall_s": trainer.elapsed_s(),
        "config": trainer.next_config,  # a knob handed over shows before its chunk trains
        "status": history.status,
        "reason": history.reason,
        "episodes": history.episodes[since["episodes"] :],
        "evals": history.evals[since["evals"] :],
        "metrics": {
            key: values[since["metrics"].get(key, 0) :] for key, values in history.metrics.items()
        },
        "noise": [p for p in _noise(trainer) if p[0] > since["noise_step"]],
    }
    if trainer.steps != since["steps"]:
        snap |= {
            "obs": trainer.obs,
            "physical": physical_state(trainer.env),
            "episode": (trainer.ep_return, trainer.ep_len),
        }
    states, timeline = trainer.callback(StateRecorder), trainer.callback(Timeline)
    if snap["episodes"] and states:
        snap["last_episode_states"] = states.last_episode_states
    if trainer.updates != since["updates"]:
        snap["agent"] = trainer.agent.drawing_state()
    if (record := last_update(trainer)) and record.update != since["recorded"]:
        snap["last_update"] = record
    if timeline and timeline.steps != since["timeline"]:
        held = set(since["timeline"])
        new = [s for s in timeline.snapshots if s.step not in held]
        snap["timeline"] = (timeline.steps, timeline.every, new)
    return snap


def apply(view: TrainerView, snap: Snapshot) -> None:
    """Bring a page's view of the trainer up to the trainer's ``snapshot``."""
    view.configure(snap["config"])
    history = view.history
    history.episodes.extend(snap["episodes"])
    history.evals.extend(snap["evals"])
    for key, values in snap["metrics"].items():
        history.metrics.setdefault(key, []).extend(values)
    if snap["noise"]:
        view.callback(NoiseTrace).points.extend(snap["noise"])
    history.status, history.reason = snap["status"], snap["reason"]
    view.steps, view.updates, view.wall_s = snap["steps"], snap["updates"], snap["wall_s"]
    if "obs" in snap:
        view.obs = snap["obs"]
        view.ep_return, view.ep_len = snap["episode"]
        set_physical_state(view.env, np.asarray(snap["physical"]))
    if "last_episode_states" in snap:
        view.callback(StateRecorder).last_episode_states = snap["last_episode_states"]
    if "agent" in snap:
        view.agent.load_drawing_state(snap["agent"])
    if "last_update" in snap:
        view.callback(UpdateTracer).last = snap["last_update"]
    if "timeline" in snap:
        timeline = view.callback(Timeline)
        steps, timeline.every, new = snap["timeline"]
        by_step = {s.step: s for s in [*timeline.snapshots, *new]}
        timeline.snapshots = [by_step[step] for step in steps]
