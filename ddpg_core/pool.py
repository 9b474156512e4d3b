"""Trainers in worker processes: a pool sized to the machine's cores, shared by all pages.

The web server's process only draws. Each live run's ``Trainer`` lives in one worker
process; the page keeps a replica of it (``ddpg_core.snapshot``) and talks to it by
messages over the worker's pipe::

    run = default_pool().open(build, config)  # built in the worker with the fewest runs
    # (a job other than a Trainer names how to read it: open(build, config, its_snapshot))
    run.call("start"); run.call("pause"); run.call("step", 200); run.call("config", config)
    state = run.call("sync", mark(replica), True)  # {snap, running, error, position, sharing}
    data = run.call("checkpoint")              # the trainer's checkpoint file, as bytes
    value = run.call("apply", fn, *args)       # fn(trainer, *args) in the worker (fn pickles)
    run.close()

``build`` must pickle (``functools.partial(Trainer, "ddpg", env_id=...)`` does): the
worker calls ``build(config)`` itself. Same recipe and seed, same History as anywhere else.
Besides Trainers, a worker trains any *job* with ``run(budget_s=...)`` that returns the
steps it did (0: nothing left to do), read by a picklable ``snapshot_fn(job, since)``
(the Compare lesson's ``compare.Comparison`` and ``compare.snapshot``; a guided
experiment's runs, ``experiments.arms.ArmRun``).

**Inside a worker** one loop does everything, so no trainer is touched by two threads: it
answers the messages on its pipe, then trains the run at the head of its queue for one
chunk (``CHUNK_S``), and again. A worker is one core, so one run trains at a time:

- runs wait in the order their learners pressed Train; a run's ``position`` is the number
  of runs ahead of it (0: training now), and it keeps its place while it waits;
- shares are fair: after ``SLICE_S`` seconds of training while another run waits, the
  head goes to the back of the queue;
- a run whose page has not synced for ``ORPHAN_S`` seconds (a closed tab, or one the
  browser put to sleep) keeps its place but is passed over until its page syncs again.

**A worker that dies** (killed, or out of memory) fails every call of its runs with
``WorkerGoneError``, and a fresh process takes its place for the next run that is opened.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
import pickle
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

from ddpg_core.checkpoint import checkpoint_bytes
from ddpg_core.nets import set_torch_threads
from ddpg_core.snapshot import snapshot
from ddpg_core.trainer import Trainer

_LOG = logging.getLogger(__name__)
CHUNK_S = 0.02  # one chunk of training; the worker answers its pipe between chunks
SLICE_S = 2.0  # a run's share of its worker's core while other runs wait
ORPHAN_S = 3.0  # a run whose page has not synced for this long is passed over
IDLE_POLL_S = 0.5  # how long an idle worker waits on its pipe at a time
NICE = 10  # a worker's priority below the web server's (Linux: about a tenth of its weight)
CALL_TIMEOUT_S = 120.0  # a call that gets no answer in this long fails (a stuck worker)

Build = Callable[[Any], Trainer]
SnapshotFn = Callable[[Any, Any], Any]


class WorkerGoneError(RuntimeError):
    """The worker process that held this run has ended; its trainer is lost."""

    def __init__(self) -> None:
        super().__init__(
            "the trainer's worker process ended, and the agent with it. Press Reset to start "
            "again (the charts show the agent as it last was)."
        )


class RemoteError(RuntimeError):
    """An exception in the worker, carried back as its message."""


def pool_size() -> int:
    """Worker processes: ``DDPG_LAB_TRAINERS`` if set, else one per core."""
    return max(1, int(os.environ.get("DDPG_LAB_TRAINERS") or os.cpu_count() or 1))


# ---------------------------------------------------------------- the page's side
class RemoteRun:
    """One trainer in one worker process, as the page sees it."""

    def __init__(self, worker: _Worker, run_id: int) -> None:
        self.worker, self.run_id = worker, run_id
        self.closed = False

    def call(self, op: str, *args: Any) -> Any:
        """Do ``op`` in the worker and return its answer (``RemoteError``, ``WorkerGoneError``)."""
        return self.worker.call(self.run_id, op, *args).result(CALL_TIMEOUT_S)

    def close(self) -> None:
        """Forget the trainer (without waiting for the worker); again does nothing."""
        if self.closed:
            return
        self.closed = True
        self.worker.runs -= 1
        with contextlib.suppress(WorkerGoneError):
            self.worker.call(self.run_id, "drop")


class Pool:
    """``size`` worker processes, started when first needed and replaced when they die."""

    def __init__(self, size: int, slice_s: float = SLICE_S) -> None:
        self._workers: list[_Worker | None] = [None] * size
        self.slice_s = slice_s
        self._lock = threading.Lock()
        self._ids = itertools.count()

    def open(self, build: Build, config: Any, snapshot_fn: SnapshotFn = snapshot) -> RemoteRun:
        """Build a trainer (or a job) with ``build(config)`` in the worker with the fewest
        runs; its syncs answer with ``snapshot_fn(job, since)``."""
        with self._lock:
            worker = self._least_busy()
            worker.runs += 1
        run = RemoteRun(worker, next(self._ids))
        try:
            run.call("build", build, config, snapshot_fn)
        except Exception:
            run.close()
            raise
        return run

    def close(self) -> None:
        """End every worker (their trainers with them)."""
        for worker in self.workers():
            worker.process.terminate()
            worker.process.wait(timeout=10)

    def workers(self) -> list[_Worker]:
        """The live workers (for tests and benches)."""
        return [w for w in self._workers if w is not None and w.alive]

    def _least_busy(self) -> _Worker:
        for i, worker in enumerate(self._workers):
            if worker is None or not worker.alive:
                self._workers[i] = _Worker(self.slice_s)
        return min(self._workers, key=lambda w: w.runs)


_POOL: Pool | None = None
_POOL_LOCK = threading.Lock()


def default_pool() -> Pool:
    """The process-wide pool (``pool_size()`` workers)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = Pool(pool_size())
        return _POOL


class _Worker:
    """One worker process and its pipe; a reader thread hands each answer to its caller.

    The process is ``python -m ddpg_core.pool FD SLICE_S``: a fresh interpreter (no threads or
    locks inherited, and not the server's main module again, as multiprocessing's spawn
    would), talking over one end of a socket pair. It ends when its end of the pipe closes.
    """

    def __init__(self, slice_s: float) -> None:
        ours, theirs = socket.socketpair()
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        self.process = subprocess.Popen(
            [sys.executable, "-m", "ddpg_core.pool", str(theirs.fileno()), str(slice_s)],
            pass_fds=(theirs.fileno(),), env={**os.environ, "PYTHONPATH": path},
        )  # fmt: skip
        theirs.close()
        self.conn = Connection(ours.detach())
        self.runs = 0  # runs placed here (``Pool`` balances on it)
        self.alive = True
        self._pending: dict[int, Future] = {}
        self._ids = itertools.count()
        self._lock = threading.Lock()  # one message at a time on the pipe
        threading.Thread(target=self._read, name="ddpg-lab-pipe", daemon=True).start()

    def call(self, run_id: int, op: str, *args: Any) -> Future:
        future: Future = Future()
        request = next(self._ids)
        message = pickle.dumps((request, run_id, op, args))
        with self._lock:
            if not self.alive:
                raise WorkerGoneError()
            self._pending[request] = future
            self.conn.send_bytes(message)
        return future

    def _read(self) -> None:
        try:
            while True:
                request, ok, value = pickle.loads(self.conn.recv_bytes())
                future = self._pending.pop(request)
                if ok:
                    future.set_result(value)
                else:
                    future.set_exception(RemoteError(value))
        except (EOFError, OSError):
            self._died()

    def _died(self) -> None:
        with self._lock:
            self.alive = False
            pending, self._pending = self._pending, {}
        _LOG.warning("trainer worker %s ended (%s)", self.process.pid, self.process.wait())
        for future in pending.values():
            future.set_exception(WorkerGoneError())


# --------------------------------------------------------------- the worker's side
def serve(conn: Connection, slice_s: float = SLICE_S) -> None:
    """A worker process: answer messages and train, until the server's end of the pipe closes.

    It runs at a lower priority (``NICE``) than the web server, so that with every core
    training, the pages' drawing and the learners' clicks still get the CPU first.
    """
    os.nice(NICE)
    set_torch_threads(1)
    try:
        _Server(conn, slice_s).loop()
    except (EOFError, OSError, KeyboardInterrupt):
        return


@dataclass
class _Run:
    trainer: Trainer  # or another job (see the module)
    snapshot_fn: SnapshotFn = snapshot
    running: bool = False
    error: str = ""
    seen: float = field(default_factory=time.monotonic)  # its page's latest sync
    slice_s: float = 0.0  # training time in its current share


class _Server:
    def __init__(self, conn: Connection, slice_s: float) -> None:
        self.conn, self.slice_s = conn, slice_s
        self.runs: dict[int, _Run] = {}
        self.queue: list[int] = []  # running runs, in the order they asked to train

    def loop(self) -> None:
        while True:
            timeout = 0.0 if self._trainable() else IDLE_POLL_S
            while self.conn.poll(timeout):
                self._answer(self.conn.recv_bytes())
                timeout = 0.0
            trainable = self._trainable()
            if trainable:
                self._train(trainable)

    # ------------------------------------------------------------ scheduling
    def _trainable(self) -> list[int]:
        """Running runs whose page is looking, in queue order (the head trains)."""
        now = time.monotonic()
        return [i for i in self.queue if now - self.runs[i].seen <= ORPHAN_S]

    def _train(self, trainable: list[int]) -> None:
        head = self.runs[trainable[0]]
        started = time.perf_counter()
        done = 0
        try:
            done = head.trainer.run(budget_s=CHUNK_S)
        except Exception as err:  # the run stops with a message; the worker goes on
            _LOG.exception("training stopped")
            head.error = f"Training stopped: {err}"
        head.slice_s += time.perf_counter() - started
        if head.error or not done:  # failed, diverged, or (a job) finished
            self._stop(trainable[0])
        elif head.slice_s >= self.slice_s and len(trainable) > 1:
            head.slice_s = 0.0
            self.queue.remove(trainable[0])
            self.queue.append(trainable[0])

    def _stop(self, run_id: int) -> None:
        self.runs[run_id].running = False
        if run_id in self.queue:
            self.queue.remove(run_id)

    def _position(self, run_id: int) -> int | None:
        trainable = self._trainable()
        return trainable.index(run_id) if run_id in trainable else None

    # -------------------------------------------------------------- messages
    def _answer(self, data: bytes) -> None:
        request, run_id, op, args = pickle.loads(data)
        try:
            answer = (request, True, getattr(self, f"_do_{op}")(run_id, *args))
        except Exception as err:  # carried back to the caller as its message
            answer = (request, False, str(err) or type(err).__name__)
        self.conn.send_bytes(pickle.dumps(answer))

    def _do_build(self, run_id: int, build: Build, config: Any, snapshot_fn: SnapshotFn) -> None:
        self.runs[run_id] = _Run(build(config), snapshot_fn)

    def _do_drop(self, run_id: int) -> None:
        if run_id in self.queue:
            self.queue.remove(run_id)
        self.runs.pop(run_id, None)

    def _do_start(self, run_id: int) -> None:
        run = self.runs[run_id]
        run.running, run.error, run.seen = True, "", time.monotonic()
        if run_id not in self.queue:
            self.queue.append(run_id)

    def _do_pause(self, run_id: int) -> None:
        self._stop(run_id)
        on_pause = getattr(self.runs[run_id].trainer, "on_pause", None)  # a Trainer's: its
        if on_pause is not None:  # last update recorded (``Trainer.on_pause``)
            on_pause()

    def _do_step(self, run_id: int, steps: int) -> int:
        return self.runs[run_id].trainer.step(steps)

    def _do_apply(self, run_id: int, fn: Callable[..., Any], *args: Any) -> Any:
        return fn(self.runs[run_id].trainer, *args)

    def _do_config(self, run_id: int, config: Any) -> None:
        self.runs[run_id].trainer.set_config(config)

    def _do_checkpoint(self, run_id: int) -> bytes:
        return checkpoint_bytes(self.runs[run_id].trainer)

    def _do_sync(self, run_id: int, since: dict, watched: bool) -> dict[str, Any]:
        run = self.runs[run_id]
        if watched:
            run.seen = time.monotonic()
        return {
            "snap": run.snapshot_fn(run.trainer, since),
            "running": run.running,
            "error": run.error,
            "position": self._position(run_id) if run.running else None,
            "sharing": len(self._trainable()),  # runs taking turns on this worker now
        }


if __name__ == "__main__":
    serve(Connection(int(sys.argv[1])), float(sys.argv[2]))
