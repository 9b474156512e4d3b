"""How long a learner waits for a guided experiment, from a fresh server.

    PYTHONPATH=. python bench/experiment_time.py                   # every experiment
    PYTHONPATH=. python bench/experiment_time.py ddpg.tau_one      # some of them
    PYTHONPATH=. python bench/experiment_time.py --seeds 3 10      # lesson 9's arms, N seeds

Each measurement runs in a fresh Python process, as the first learner on a fresh server
waits: the pool's workers start with its first run, and no arm has been trained yet (not
even the lesson's default, which later experiments of the lesson reuse). It prints the
seconds from the call to the result.

``--seeds N ...`` times lesson 9's experiment design (``experiments/ddpg.py``: the fast
preset beside one change, 6,000 steps each, no stop at the first solve) on seeds 0..N-1
for each N, for two of its changes (τ = 1, and hard copies every C = 500 updates),
through ``arms.sweep`` as the experiments call it: what 10 seeds would cost against 3.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

TAU_ONE = ("τ = 1", {"tau": 1.0})
HARD_COPY = ("copies every C = 500 updates", {"target_copy_every": 500})


def _one_experiment(key: str) -> str:
    from ddpg_core.experiments import registry

    [experiment] = [e for lesson in registry().values() for e in lesson if e.key == key]
    result = experiment.run(lambda fraction, text: None)
    return result.measured.replace("\n", " ")


def _one_design(label: str, seeds: int) -> str:
    from ddpg_core.experiments import ddpg
    from ddpg_core.experiments.arms import Arm, sweep

    changes = dict([TAU_ONE, HARD_COPY])[label]
    change = Arm(label, "ddpg", changes)
    found = sweep(ddpg.DEFAULT, (change,), range(seeds), ddpg.STEPS, lambda fraction, text: None)
    return found.measured.replace("\n", " ")


def _child(args: list[str]) -> None:
    began = time.perf_counter()
    said = _one_design(args[1], int(args[2])) if args[0] == "design" else _one_experiment(args[1])
    print(f"{time.perf_counter() - began:.1f}\t{said}")


def _time(args: list[str]) -> tuple[float, str]:
    out = subprocess.run([sys.executable, __file__, "--child", *args], capture_output=True,
                         text=True, check=True).stdout.strip().splitlines()[-1]  # fmt: skip
    seconds, said = out.split("\t")
    return float(seconds), said


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("keys", nargs="*", help="experiment keys (default: every one)")
    parser.add_argument("--seeds", type=int, nargs="+", help="lesson 9's design on N seeds")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(args.child)
        return
    if args.seeds:
        jobs = [["design", label, str(n)] for label, _ in (TAU_ONE, HARD_COPY) for n in args.seeds]
    else:
        from ddpg_core.experiments import registry

        keys = args.keys or [e.key for lesson in registry().values() for e in lesson]
        jobs = [["experiment", key] for key in keys]
    print("what\tseconds from a fresh process\twhat it measured")
    for job in jobs:
        seconds, said = _time(job)
        print(f"{' '.join(job[1:])}\t{seconds:.1f}\t{said}", flush=True)


if __name__ == "__main__":
    main()
