"""Where a DDPG training step's time goes, and gradient updates per second.

    python bench/profile_step.py            # fast and paper presets on Pendulum-v1
    python bench/profile_step.py --steps 3000

Each phase is timed by wrapping the method that does it on one trainer's own
objects (no change to the library): environment (env.step), action selection
(agent.act), sampling (buffer.sample), and the parts of DDPGAgent.update: the
critic target y, the forward passes of the critic and actor losses, the target
update, and what is left of update(): both backward passes and Adam steps.
Bookkeeping is the rest of the step (storing, History, logging, evaluation every
500 steps). It also times one greedy evaluation (10 episodes) on its own.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable

from ddpg_core.agents import get_algo
from ddpg_core.nets import set_torch_threads
from ddpg_core.trainer import Trainer

PHASES = {
    "environment": ("env", "step"),
    "action selection": ("agent", "act"),
    "sampling": ("buffer", "sample"),
}
UPDATE_PARTS = {  # the equations DDPGAgent.update puts together
    "critic target y": "critic_target",
    "critic loss (forward)": "critic_loss",
    "actor loss (forward)": "actor_loss",
    "target update": "update_targets",
}
UPDATE = "backward passes + Adam steps"  # what DDPGAgent.update does besides its parts


def timed(fn: Callable, totals: dict[str, float], name: str) -> Callable:
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[name] += time.perf_counter() - t0

    return wrapper


def profile(preset: str, steps: int) -> None:
    config = get_algo("ddpg").config(preset, learning_starts=1_000)
    trainer = Trainer("ddpg", config, "Pendulum-v1", seed=0, eval_every=500)
    trainer.run(steps=1_000)  # past the random warm-up: every step now learns
    totals: dict[str, float] = defaultdict(float)
    for name, (owner, method) in PHASES.items():
        obj = getattr(trainer, owner)
        setattr(obj, method, timed(getattr(obj, method), totals, name))
    agent = trainer.agent
    for name, method in UPDATE_PARTS.items():
        setattr(agent, method, timed(getattr(agent, method), totals, name))
    agent.update = timed(agent.update, totals, UPDATE)
    t0 = time.perf_counter()
    trainer.run(steps=steps)
    total = time.perf_counter() - t0
    totals[UPDATE] -= sum(totals[name] for name in UPDATE_PARTS)
    totals["bookkeeping (incl. evaluation)"] = total - sum(totals.values())
    print(f"\n{preset} preset: {1e3 * total / steps:.2f} ms per training step ({steps} steps)")
    for name, seconds in totals.items():
        print(f"  {name:32s} {1e3 * seconds / steps:6.3f} ms  {100 * seconds / total:5.1f} %")


def throughput(preset: str, updates: int) -> None:
    config = get_algo("ddpg").config(preset, learning_starts=0)
    trainer = Trainer("ddpg", config, "Pendulum-v1", seed=0, eval_every=10**9)
    trainer.run(steps=config.batch_size)
    batch = trainer.buffer.sample(config.batch_size)
    trainer.agent.update(batch)
    t0 = time.perf_counter()
    for _ in range(updates):
        trainer.agent.update(batch)
    rate = updates / (time.perf_counter() - t0)
    print(f"{preset} preset: {rate:,.0f} gradient updates per second (batch {config.batch_size})")


def evaluation(preset: str, repeats: int = 20) -> None:
    """One greedy evaluation of the Trainer's 10 episodes (``Trainer.evaluate``: returns,
    predicted Q, Monte Carlo returns), the mean of ``repeats`` after one to warm up."""
    trainer = Trainer("ddpg", get_algo("ddpg").config(preset), "Pendulum-v1", seed=0)
    trainer.evaluate()
    t0 = time.perf_counter()
    for _ in range(repeats):
        trainer.evaluate()
    ms = 1e3 * (time.perf_counter() - t0) / repeats
    print(f"{preset} preset: {ms:.1f} ms per greedy evaluation of {trainer.eval_episodes} episodes")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2_000)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    set_torch_threads(args.threads)
    print(f"torch threads: {args.threads}")
    for preset in ("fast", "paper"):
        throughput(preset, 500)
    for preset in ("fast", "paper"):
        evaluation(preset)
    for preset in ("fast", "paper"):
        profile(preset, args.steps)


if __name__ == "__main__":
    main()
