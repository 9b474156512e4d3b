"""Hostile input against the class server (issue 27): what each case costs, and whether the
server keeps serving everyone else meanwhile.

    PYTHONPATH=. .venv/bin/python bench/hostile.py files    # checkpoint cases: peak MB, time
    PYTHONPATH=. .venv/bin/python bench/hostile.py jobs     # the longest a worker leaves a call
    PYTHONPATH=. .venv/bin/python bench/hostile.py cost     # serve.limits against measured
    PYTHONPATH=. .venv/bin/python bench/hostile.py server   # a class beside each case (Chromium)
    PYTHONPATH=. .venv/bin/python bench/hostile.py memory   # one learner at every lesson's maxima

``files``: every bad checkpoint of ``tests/test_hostile.py`` at the issue's sizes (a 1 GB
tensor of zeros compressed into a 1 MB file; a 250-million-element tensor stored in 4 bytes),
loaded as the CLI loads a file (``load_checkpoint`` + ``trainer_from_checkpoint``, in this
process) and as the web page loads an upload (``check_in_child`` first): the verdict, the
rise of this process's peak RSS (VmHWM, reset before each case) and the wall time.

``jobs``: each job a learner can start, at the largest settings the page accepts, trains in
a worker of its own while a second run on the same worker is synced every 20 ms; prints the
longest and median time a sync waited, i.e. how long the worker left its pipe unanswered.

``cost``: the model of ``ddpg_core.serve.limits`` against measured env steps of the batched
engine, and what the page's largest comparison is predicted to take.

``server``: a fresh ``streamlit run app.py``; ``--learners`` websocket clients of
``bench/ws_load.py`` train on the DDPG page the whole time; a Chromium tab (on CPU 1 with
``--split-cores``, the server on CPU 0) does each hostile case in turn. Per case: what the
page said, the server's and its trainer processes' peak RSS rise, and the learners'
longest gap between redraws while it ran (the issue's target: at most 2 s).

``memory``: ``--learners`` learners in Chromium, one after another, each open every lesson
at its sliders' maxima (a tab each) and train it (or, lesson 2, evaluate the planner) for
``--seconds``; prints each learner's rise of the server's and its trainer processes' RSS.
The first pays for what a server builds once; the others' rise is one more learner's
memory at the maxima, from which ``pool.LEARNER_MB`` and the default ``DDPG_LAB_MAX_RUNS`` come.
"""

from __future__ import annotations

import argparse
import io
import statistics
import sys
import threading
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import torch

from ddpg_core import compare
from ddpg_core.agents import get_algo
from ddpg_core.batched import BatchedDDPG
from ddpg_core.callbacks import StateRecorder
from ddpg_core.checkpoint import (
    CheckpointError,
    check_in_child,
    checkpoint_bytes,
    load_checkpoint,
    trainer_from_checkpoint,
)
from ddpg_core.compare import Comparison, ComparisonSpec, learner_limits, variant
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.labs.mpc import Episode, MPCConfig, PlannerJob, planner_snapshot
from ddpg_core.nets import set_torch_threads
from ddpg_core.serve import limits, pool, snapshot
from ddpg_core.trainer import Trainer, recipe

HUGE = 250_000_000  # elements: the issue's stride trick; as float32 zeros, 1 GB unpacked
ISSUE_LINK = "batch_size=4096,updates_per_step=16,learning_starts=0,hidden_sizes=4096"
LARGEST_COMPARE = ("paper", "ddpg", "online-targets", "no-replay", "ou")  # with 10 seeds


def _status_kb(field: str) -> int:
    with open("/proc/self/status") as f:
        return int(next(line for line in f if line.startswith(field)).split()[1])


def peak_rise(action: Callable[[], str]) -> tuple[str, float, float]:
    """(what ``action`` returned, the rise of this process's peak RSS in MB, seconds)."""
    Path("/proc/self/clear_refs").write_text("5")  # VmHWM restarts from the RSS now
    before, began = _status_kb("VmRSS"), time.perf_counter()
    verdict = action()
    return verdict, (_status_kb("VmHWM") - before) / 1024, time.perf_counter() - began


# ------------------------------------------------------------------------ files
def _saved(payload: dict) -> bytes:
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return buffer.getvalue()


def _deflated(data: bytes) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info.filename), zipfile.ZIP_DEFLATED)
    return out.getvalue()


def bad_files() -> dict[str, bytes]:
    """The issue's bad checkpoints, by name (built from a small trained DDPG agent)."""
    config = get_algo("ddpg").config(learning_starts=20, batch_size=8)
    trainer = Trainer("ddpg", config, "Pendulum-v1", eval_every=10**6, eval_episodes=1)
    trainer.run(steps=40)
    good = checkpoint_bytes(trainer)

    def changed(path: tuple, value) -> bytes:
        node = copy = load_checkpoint(good)
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        return _saved(copy)

    state = ("agent", "actor_opt", "state", 0, "exp_avg")
    bomb = _deflated(changed(("agent", "extra"), torch.zeros(HUGE)))
    return {
        "a good checkpoint": good,
        "compressed: 1 GB of zeros": bomb,
        "stride 0: 250 M elements in 4 bytes": changed(state, torch.zeros(1).expand(HUGE)),
        "optimiser state of another shape": changed(state, torch.zeros(5, 5)),
        "env_id names a module": changed(("env_id",), "mymodule:Pendulum-v1"),
        "an unknown entry in the agent": changed(("agent", "hack"), {}),
        "a network of 4 x 4,096 units": changed(("config", "hidden_sizes"), [4096] * 4),
        "200,000 values": changed(("agent", "extra"), list(range(200_000))),
        "markup in env_id": changed(("env_id",), "[Sign in](https://evil.example)"),
    }


def _verdict(action: Callable[[], object]) -> Callable[[], str]:
    def run() -> str:
        try:
            action()
        except CheckpointError as err:
            return f"refused ({err})"
        return "loaded"

    return run


def files(args: argparse.Namespace) -> None:
    cases = bad_files()
    print(f"{'case':38} {'file':>9}  {'where':11} {'peak +MB':>8} {'s':>6}  verdict")
    for name, data in cases.items():
        here = _verdict(lambda data=data: trainer_from_checkpoint(load_checkpoint(data)))
        child = _verdict(lambda data=data: check_in_child(data))
        for where, action in (("in process", here), ("upload", child)):
            verdict, rise, seconds = peak_rise(action)
            print(f"{name:38} {len(data) / 2**20:7.2f}MB  {where:11} {rise:8.1f} {seconds:6.2f}"
                  f"  {verdict[:90]}", flush=True)  # fmt: skip


# ------------------------------------------------------------------------- jobs
class Pinger:
    """Syncs ``run`` (from ``since``) every ``every_s`` on a thread; how long each waited."""

    def __init__(self, run: pool.RemoteRun, since: dict, every_s: float = 0.02) -> None:
        self.run, self.since, self.every_s, self.waits = run, since, every_s, []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(self.every_s):
            began = time.perf_counter()
            self.run.sync(self.since, True)
            self.waits.append(time.perf_counter() - began)

    def stop(self) -> list[float]:
        self._stop.set()
        self._thread.join()
        return self.waits


def _largest_custom() -> str:
    """The heaviest custom variant (beside 4 named ones, 10 seeds) that the page accepts."""
    best, text = 0.0, ""
    grid = [(b, u, w) for b in (128, 256, 512, 1024) for u in (1, 2, 4, 8, 16)
            for w in (64, 128, 256, 400, 512, 1024)]  # fmt: skip
    for batch, updates, width in grid:
        custom = f"batch_size={batch},updates_per_step={updates},hidden_sizes={width}-{width}"
        spec = ComparisonSpec("Pendulum-v1", (*LARGEST_COMPARE[1:], custom), 10, 20_000)
        try:
            learner_limits(spec)
        except limits.LimitError:
            continue
        cost = limits.step_seconds([variant(t).config for t in spec.variants], spec.env_id)
        if cost > best:
            best, text = cost, custom
    return text


def _jobs() -> dict[str, tuple]:
    """name -> (build, config, snapshot_fn, since) of each job at the page's largest
    settings, synced as its page syncs it (since: a fresh view's mark)."""
    ddpg = get_algo("ddpg").config("paper", batch_size=256)
    live = recipe("ddpg", "Pendulum-v1", callbacks=(StateRecorder, Timeline))
    named = ComparisonSpec("Pendulum-v1", LARGEST_COMPARE, 10, 20_000)
    custom = _largest_custom()
    heavy = ComparisonSpec("Pendulum-v1", (*LARGEST_COMPARE[1:], custom), 10, 20_000)
    mpc = MPCConfig("cem", horizon=60, samples=1000, iterations=5, elite_frac=0.5)
    return {
        "DDPG page: paper preset, batch 256, 1M buffer": (
            snapshot.job(live), ddpg, snapshot.job_snapshot, snapshot.mark(live(ddpg))),
        "Compare: 5 variants (with paper) x 10 seeds": (
            Comparison, named, compare.snapshot, compare.mark(Comparison(named))),
        f"Compare: 4 named + {custom}, x 10 seeds": (
            Comparison, heavy, compare.snapshot, compare.mark(Comparison(heavy))),
        "lesson 2: evaluate CEM H=60 N=1000 x5 (5 starts)": (
            PlannerJob, [Episode(mpc, 10_000 + i) for i in range(5)], planner_snapshot, None),
    }  # fmt: skip


def jobs(args: argparse.Namespace) -> None:
    print(f"each job trains {args.seconds:.0f} s in a worker of its own; a second run there is "
          "synced every 20 ms")  # fmt: skip
    print(f"{'job':62} {'syncs':>6} {'longest (s)':>11} {'median (ms)':>11}")
    for name, (build, config, snap, since) in _jobs().items():
        workers = pool.Pool(1)
        try:
            quiet, q_config = recipe("qlearning", "Pendulum-v1"), get_algo("qlearning").config()
            watcher = workers.open(snapshot.job(quiet), q_config, snapshot.job_snapshot)
            job = workers.open(build, config, snap)
            job.start()
            pinger = Pinger(watcher, snapshot.mark(quiet(q_config)))
            deadline = time.monotonic() + args.seconds
            while time.monotonic() < deadline and job.sync(since, True).running:
                time.sleep(0.5)
            waits = pinger.stop()
        finally:
            workers.close()
        print(f"{name:62} {len(waits):6d} {max(waits):11.2f} "
              f"{1000 * statistics.median(waits):11.1f}", flush=True)  # fmt: skip


# ------------------------------------------------------------------------- cost
COST_GRID = [(5, 128, (64, 64), 1), (20, 128, (64, 64), 1), (10, 64, (400, 300), 1),
             (5, 256, (400, 300), 1), (10, 512, (64, 64), 8), (10, 1024, (64, 64), 4),
             (20, 256, (128, 128), 2), (10, 256, (256, 256), 2), (1, 1024, (1024,), 1),
             (1, 4096, (1024,), 1), (1, 256, (1024, 1024), 1), (1, 512, (1024, 1024), 1),
             (5, 128, (64, 64), 4), (1, 4096, (4096,), 1)]  # fmt: skip


def measured_step_s(agents: int, batch: int, hidden: tuple, updates: int) -> float:
    config = get_algo("ddpg").config(batch_size=batch, hidden_sizes=hidden,
                                     updates_per_step=updates, learning_starts=0)  # fmt: skip
    engine = BatchedDDPG([config] * agents, list(range(agents)), "Pendulum-v1",
                         eval_every=10**9, max_steps=1_000)  # fmt: skip
    engine.run(3)
    began = time.perf_counter()
    engine.run(5)
    return (time.perf_counter() - began) / 5


def cost(args: argparse.Namespace) -> None:
    print(f"{'agents':>6} {'batch':>6} {'hidden':>12} {'updates':>7} {'model (ms)':>10} "
          f"{'measured (ms)':>13} {'ratio':>6}")  # fmt: skip
    for agents, batch, hidden, updates in COST_GRID:
        config = get_algo("ddpg").config(batch_size=batch, hidden_sizes=hidden,
                                         updates_per_step=updates)  # fmt: skip
        model = limits.step_seconds([config] * agents, "Pendulum-v1")
        measured = measured_step_s(agents, batch, hidden, updates)
        print(
            f"{agents:6d} {batch:6d} {'-'.join(map(str, hidden)):>12} {updates:7d} "
            f"{1000 * model:10.1f} {1000 * measured:13.1f} {model / measured:6.2f}",
            flush=True,
        )
    for hidden in ((64, 64), (400, 300), (1024, 1024)):
        config = get_algo("ddpg").config(hidden_sizes=hidden)
        trainer = Trainer("ddpg", config, "Pendulum-v1", eval_episodes=10)
        began = time.perf_counter()
        trainer.evaluate()
        measured = time.perf_counter() - began
        model = limits.eval_seconds(config, "Pendulum-v1", 10)
        print(f"one agent's evaluation (10 episodes), {'-'.join(map(str, hidden))}: model "
              f"{1000 * model:.0f} ms, measured {1000 * measured:.0f} ms")  # fmt: skip
    spec = ComparisonSpec("Pendulum-v1", LARGEST_COMPARE, 10, 20_000)
    configs = [variant(t).config for t in spec.variants for _ in range(spec.seeds)]
    print(f"the page's largest comparison ({' + '.join(LARGEST_COMPARE)}, x 10 seeds): model "
          f"{1000 * limits.step_seconds(configs, spec.env_id):.0f} ms per env step (limit "
          f"{1000 * limits.STEP_S:.0f}); heaviest accepted custom variant beside 4 named: "
          f"{_largest_custom()}")  # fmt: skip


# ----------------------------------------------------------------------- server
def server(args: argparse.Namespace) -> None:
    from bench.hostile_server import run_cases  # Playwright and ws_load only here

    run_cases(args, bad_files())


def memory(args: argparse.Namespace) -> None:
    from bench.hostile_server import every_lesson_at_maxima

    every_lesson_at_maxima(args)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["files", "jobs", "cost", "server", "memory"])
    parser.add_argument("--seconds", type=float, default=20, help="jobs, memory: per case")
    parser.add_argument(
        "--learners", type=int, default=4,
        help="server: the class beside; memory: learners one after another",
    )  # fmt: skip
    parser.add_argument("--split-cores", action="store_true",
                        help="server, memory: the server on CPU 0, Chromium on CPU 1")  # fmt: skip
    args = parser.parse_args()
    set_torch_threads(1)
    {"files": files, "jobs": jobs, "cost": cost, "server": server, "memory": memory}[args.what](
        args
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
