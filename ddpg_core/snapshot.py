"""A trainer's progress as compact, picklable deltas, and a replica that draws from them.

When a trainer trains in another process (``ddpg_core.pool``), the page keeps a *replica*:
a Trainer built by the same recipe that never trains. Each redraw asks for what changed
since the replica's ``mark`` and applies it::

    snap = snapshot(trainer, mark(replica))   # in the training process
    apply(replica, snap)                      # in the page's process

A snapshot holds the new tail of the History (episodes, evaluations, metric rows, noise),
the counters, the current observation and physical state, the last episode's states, and
the agent's weights without optimiser state (only when it learned since the mark), and
the latest recorded update (``Trainer.last_update``) when it is new, and the timeline's new
snapshots with the steps it keeps (``Trainer.timeline``). The
replica then reads as the trainer does: same History, same counters, same network outputs.
The replay buffer, the optimisers and the random generators stay with the trainer.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ddpg_core.envs import physical_state, set_physical_state
from ddpg_core.trainer import Trainer

Mark = dict[str, Any]
Snapshot = dict[str, Any]


def mark(trainer: Trainer) -> Mark:
    """What a replica already holds: lengths of the History's lists, steps and updates."""
    history = trainer.history
    return {
        "episodes": len(history.episodes),
        "evals": len(history.evals),
        "metrics": {key: len(values) for key, values in history.metrics.items()},
        "noise_step": history.noise[-1][0] if history.noise else -1,
        "steps": trainer.steps,
        "updates": trainer.updates,
        "recorded": trainer.last_update.update if trainer.last_update else 0,
        "timeline": trainer.timeline.steps if trainer.timeline else [],
    }


def snapshot(trainer: Trainer, since: Mark) -> Snapshot:
    """What changed in ``trainer`` since ``since`` (a replica's ``mark``)."""
    history = trainer.history
    snap: Snapshot = {
        "steps": trainer.steps,
        "updates": trainer.updates,
        "wall_s": trainer.elapsed_s(),
        "config": trainer.config,
        "status": history.status,
        "reason": history.reason,
        "episodes": history.episodes[since["episodes"] :],
        "evals": history.evals[since["evals"] :],
        "metrics": {
            key: values[since["metrics"].get(key, 0) :] for key, values in history.metrics.items()
        },
        "noise": [p for p in history.noise if p[0] > since["noise_step"]],
    }
    if trainer.steps != since["steps"]:
        snap |= {
            "obs": trainer.obs,
            "physical": physical_state(trainer.env),
            "episode": (trainer.ep_return, trainer.ep_len),
        }
    if snap["episodes"]:
        snap["last_episode_states"] = trainer.last_episode_states
    if trainer.updates != since["updates"]:
        snap["agent"] = trainer.agent.drawing_state()
    if trainer.last_update and trainer.last_update.update != since["recorded"]:
        snap["last_update"] = trainer.last_update
    if trainer.timeline and trainer.timeline.steps != since["timeline"]:
        held = set(since["timeline"])
        new = [s for s in trainer.timeline.snapshots if s.step not in held]
        snap["timeline"] = (trainer.timeline.steps, trainer.timeline.every, new)
    return snap


def apply(replica: Trainer, snap: Snapshot) -> None:
    """Bring ``replica`` (built as the trainer was) up to the trainer's ``snapshot``."""
    if snap["config"] != replica.config:
        replica.agent.configure(snap["config"])
        replica.config = snap["config"]
    history = replica.history
    history.episodes.extend(snap["episodes"])
    history.evals.extend(snap["evals"])
    for key, values in snap["metrics"].items():
        history.metrics.setdefault(key, []).extend(values)
    history.noise.extend(snap["noise"])
    history.status, history.reason = snap["status"], snap["reason"]
    replica.steps, replica.updates, replica.wall_s = snap["steps"], snap["updates"], snap["wall_s"]
    if "obs" in snap:
        replica.obs = snap["obs"]
        replica.ep_return, replica.ep_len = snap["episode"]
        set_physical_state(replica.env, np.asarray(snap["physical"]))
    if "last_episode_states" in snap:
        replica.last_episode_states = snap["last_episode_states"]
    if "agent" in snap:
        replica.agent.load_drawing_state(snap["agent"])
    if "last_update" in snap:
        replica.last_update = snap["last_update"]
    if "timeline" in snap:
        steps, replica.timeline.every, new = snap["timeline"]
        by_step = {s.step: s for s in [*replica.timeline.snapshots, *new]}
        replica.timeline.snapshots = [by_step[step] for step in steps]
