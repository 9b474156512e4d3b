"""What a page's view of a live trainer costs the web server's process, against the whole
Trainer that the page kept as its replica before (``ddpg_core.serve.snapshot.TrainerView``).

    python bench/page_views.py                  # the live lessons' recipes, 20 copies each
    python bench/page_views.py --copies 40 --trained-steps 10000

For each lesson's live recipe it builds ``--copies`` Trainers and keeps them (the replica
as it was), or as many views (each made from a fresh Trainer, which is then dropped), and
prints the resident memory each one added (VmRSS, after a garbage collection) and the time
to make one; each count runs in a fresh process of its own, so no memory freed by an
earlier count is reused. Then, for lesson 9's recipe, a trainer trains
``--trained-steps`` env steps and ``--copies`` of each kind are brought up to it by
pickled snapshots, as a page's sync does: what a learner who has trained that long holds
here. One torch thread, as the server sets it.
"""

from __future__ import annotations

import argparse
import gc
import pickle
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from ddpg_core.agents import get_algo
from ddpg_core.callbacks import NoiseTrace, StateRecorder
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer
from ddpg_core.nets import set_torch_threads
from ddpg_core.serve.snapshot import TrainerView, apply, mark, snapshot
from ddpg_core.trainer import Trainer, recipe

ENV = "Pendulum-v1"
KINDS = ("trainer", "view")
# The live trainers' recipes as the pages build them (pages/*.py: build = recipe(...)).
RECIPES: dict[str, tuple[str, Callable[..., Trainer]]] = {
    "lesson 2, DDPG": ("ddpg", recipe("ddpg", ENV, eval_every=1_000, eval_episodes=5,
                                      callbacks=(StateRecorder,))),
    "lesson 5, Q-learning": ("qlearning", recipe("qlearning", ENV, eval_every=5_000,
                                                  eval_episodes=5)),
    "lesson 6, DQN": ("dqn", recipe("dqn", ENV, eval_every=1_000, eval_episodes=5,
                                    callbacks=(Timeline, UpdateTracer))),
    "lesson 8, DPG": ("dpg", recipe("dpg", ENV, eval_every=1_000, eval_episodes=5,
                                    callbacks=(Timeline, UpdateTracer))),
    "lesson 9, DDPG": ("ddpg", recipe("ddpg", ENV, callbacks=(StateRecorder, NoiseTrace,
                                                               Timeline, UpdateTracer))),
}  # fmt: skip


def rss_kb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096 / 1024


def kept(make: Callable[[], object], copies: int) -> tuple[float, float]:
    """KB of resident memory each of ``copies`` objects from ``make()`` adds, kept alive,
    and the ms one takes to make."""
    gc.collect()
    before, began = rss_kb(), time.perf_counter()
    objects = [make() for _ in range(copies)]
    ms = 1000 * (time.perf_counter() - began) / copies
    gc.collect()
    kb = (rss_kb() - before) / copies
    del objects
    gc.collect()
    return kb, ms


def count(name: str, kind: str, copies: int, trained: bytes | None) -> tuple[float, float]:
    """In this process: KB and ms per object of ``kind`` ("trainer" or "view") for recipe
    ``name``; brought up to the trained trainer's pickled snapshot if one is given."""
    algo, build = RECIPES[name]
    config = get_algo(algo).config()
    fresh = build(config)  # imports and first-call costs out of the way
    snap = b""  # the trained trainer's snapshot since a fresh run: every copy's first sync
    if trained is not None:
        snap = pickle.dumps(snapshot(pickle.loads(trained), mark(fresh)))
    del fresh
    gc.collect()

    def make() -> object:
        obj = build(config) if kind == "trainer" else TrainerView(build(config))
        if snap:
            apply(obj, pickle.loads(snap))
        return obj

    return kept(make, copies)


def in_child(name: str, kind: str, copies: int, trained: str = "") -> tuple[float, float]:
    """``count`` in a fresh process (this script with ``--one``)."""
    argv = [sys.executable, __file__, "--one", name, kind, "--copies", str(copies)]
    out = subprocess.run([*argv, *(["--trained", trained] if trained else [])],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    kb, ms = out.split()[-2:]
    return float(kb), float(ms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--copies", type=int, default=20)
    parser.add_argument("--trained-steps", type=int, default=10_000)
    parser.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--trained", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    set_torch_threads(1)
    if args.one:  # a child: one count
        trained = Path(args.trained).read_bytes() if args.trained else None
        print(*count(*args.one, args.copies, trained))
        return
    print(f"{'recipe':<22} {'Trainer KB':>11} {'view KB':>8} {'ratio':>6} "
          f"{'Trainer ms':>11} {'view ms':>8}")  # fmt: skip
    for name in RECIPES:
        (whole, whole_ms), (view, view_ms) = (in_child(name, k, args.copies) for k in KINDS)
        print(f"{name:<22} {whole:>11.0f} {view:>8.0f} {whole / view:>5.1f}x "
              f"{whole_ms:>11.1f} {view_ms:>8.1f}")  # fmt: skip
    name = "lesson 9, DDPG"
    algo, build = RECIPES[name]
    trainer = build(get_algo(algo).config())
    began = time.perf_counter()
    trainer.run(steps=args.trained_steps)
    took = time.perf_counter() - began
    with tempfile.NamedTemporaryFile(suffix=".pkl") as file:
        file.write(pickle.dumps(trainer))
        file.flush()
        (whole, _), (view, _) = (in_child(name, k, args.copies, file.name) for k in KINDS)
    print(f"\n{name} after {args.trained_steps:,} env steps of training ({took:.0f} s), each "
          f"brought up to it by one snapshot: a Trainer as replica {whole:.0f} KB, a view "
          f"{view:.0f} KB ({whole / view:.1f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
