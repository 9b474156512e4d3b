"""Jobs in worker processes: a pool sized to the machine's cores, shared by all pages.

The web server's process only draws. Each live run's *job* (a live trainer, a Compare
lesson's comparison, a guided experiment's run, a planner's episodes) lives in one worker
process; the page keeps a view of what it draws and talks to the job by messages over
the worker's pipe::

    run = default_pool().open(build, config, snapshot_fn, owner=session_id)
    run.start()                                # train it, chunk after chunk, in turns
    stopped = run.start_and_wait()             # ... a future, resolved once it has stopped
    run.pause()                                # stop after this chunk; then job.pause()
    state = run.sync(since)                    # a Sync: snap, running, error, position...
    value = run.apply(fn, *args)               # fn(job, *args) in the worker (fn pickles)
    states = follow([run], [stopped], report)  # sync until each has stopped (no polling)
    run.close()

``build(config)``, called in the worker, makes the job, and must pickle
(``functools.partial`` of a module-level function does); ``snapshot_fn(job, since)``
says what changed since the page's view was brought up to date. A **job** offers
(``Job``) ``run(budget_s)``, which works for about ``budget_s`` seconds, checking its
deadline after each environment step, and returns the steps it did (0: nothing left to
do, and the pool stops it), and ``pause()``, for what it does when its page pauses it.
``ddpg_core.serve.snapshot.TrainerJob`` (a live Trainer), ``compare.Comparison``,
``experiments.arms.ArmRun`` and ``ArmBatch``, and ``planning.PlannerJob`` are the jobs.

**Inside a worker** one loop does everything, so no job is touched by two threads: it
answers the messages on its pipe, then trains the run at the head of its queue for one
chunk (``CHUNK_S``), and again. A worker is one core, so one run trains at a time:

- runs wait in the order their learners pressed Train; a run's ``position`` is the number
  of runs ahead of it (0: training now), and it keeps its place while it waits;
- shares are fair: after ``SLICE_S`` seconds of training while another run waits, the
  head goes to the back of the queue;
- a run whose page has not synced for ``ORPHAN_S`` seconds (a closed tab, or one the
  browser put to sleep) keeps its place but is passed over until its page syncs again.

**Limits.** The pool holds at most ``max_runs()`` runs that learners opened
(``DDPG_LAB_MAX_RUNS``; by default what half of this machine's memory holds, at
``LEARNER_MB`` a learner) and ``max_runs_per_session()`` per learner
(``DDPG_LAB_MAX_RUNS_PER_SESSION``); beyond them ``open`` raises ``ServerFullError``, whose
message a page shows. The server's own jobs (guided experiments: every learner shares
their runs) have no owner and no cap.

**A worker that dies** (killed, or out of memory) fails every call of its runs with
``WorkerGoneError``. **A worker that stops answering** is found by the pool's watchdog:
while a worker has runs, it is pinged every ``PING_S``; one that leaves a ping (or any
call that must be answered at once) unanswered for ``WATCHDOG_S`` (``DDPG_LAB_WATCHDOG_S``)
while computing for half that long is stuck in one long step, and is killed; so is one
that answers nothing for ``HANG`` times as long with no CPU (hung). A worker that waited
for the CPU on a busy machine is not stuck. A killed worker's runs' calls fail with
``WorkerGoneError(STUCK)``. Either way a fresh process takes its place for the next run
that is opened, on the worker whose queue (runs training) is shortest.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
import pickle
import queue
import socket
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Hashable, Sequence
from concurrent import futures
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, NamedTuple, Protocol

_LOG = logging.getLogger(__name__)
CHUNK_S = 0.02  # one chunk of training; the worker answers its pipe between chunks
SLICE_S = 2.0  # a run's share of its worker's core while other runs wait
ORPHAN_S = 3.0  # a run whose page has not synced for this long is passed over
IDLE_POLL_S = 0.5  # how long an idle worker waits on its pipe at a time
NICE = 10  # a worker's priority below the web server's (Linux: about a tenth of its weight)
CALL_TIMEOUT_S = 30.0  # a call answered at once that gets no answer in this long fails
PING_S = 1.0  # how often the watchdog pings a worker that has runs
JOINING = ("build", "start")  # the calls that add a run that will train (``_Worker.busy``)
WATCHDOG_S = float(os.environ.get("DDPG_LAB_WATCHDOG_S") or 5.0)  # unanswered this long: killed
HANG = 6  # ... unless it had no CPU meanwhile (a busy machine): then at HANG x WATCHDOG_S
RUNS_PER_SESSION = 8  # a lesson's live trainer each, Compare and lesson 2's planner
# What one learner who opened every lesson at its largest settings holds, server and
# trainer processes together: 124-162 MB measured after 20 s of training on each
# (bench/hostile.py memory; BENCHMARKS.md, "Safe to host"), with room for buffers that fill.
LEARNER_MB = 250

ENDED = (
    "the trainer's worker process ended, and the agent with it. Press Reset to start "
    "again (the charts show the agent as it last was)."
)
STUCK = (
    "the trainer did not answer and was restarted: press Reset (the charts show the agent "
    "as it last was)."
)


class Job(Protocol):
    """What a worker trains (see the module)."""

    def run(self, budget_s: float) -> int:
        """Work for about ``budget_s`` seconds; the env steps done (at least 1 for any
        progress), or 0 when nothing is left to do."""
        ...

    def pause(self) -> None:
        """The page paused the job (after its current chunk)."""
        ...


Build = Callable[[Any], Job]
SnapshotFn = Callable[[Any, Any], Any]


class Sync(NamedTuple):
    """A job as one sync found it: ``snapshot_fn(job, since)`` (``snap``); whether it is
    training (``running``); why it stopped, if it failed (``error``, "Training stopped:
    ..."); the runs ahead of it for its worker's core (``position``; 0: training now, None:
    not training); the runs taking turns on its worker, itself included (``sharing``)."""

    snap: Any
    running: bool
    error: str
    position: int | None
    sharing: int


class WorkerGoneError(RuntimeError):
    """The worker process that held this run has ended (``ENDED``) or was killed because
    it stopped answering (``STUCK``); its job is lost."""

    def __init__(self, why: str = ENDED) -> None:
        super().__init__(why)
        self.stuck = why == STUCK


class RemoteError(RuntimeError):
    """An exception in the worker, carried back as its message."""


class ServerFullError(RuntimeError):
    """The pool holds as many runs as it may (for the server, or for one learner)."""


def _env_int(name: str, default: int) -> int:
    return max(1, int(os.environ.get(name) or default))


def pool_size() -> int:
    """Worker processes: ``DDPG_LAB_TRAINERS`` if set, else one per core."""
    return _env_int("DDPG_LAB_TRAINERS", os.cpu_count() or 1)


def max_runs() -> int:
    """Runs learners may hold at once: ``DDPG_LAB_MAX_RUNS``, else as many as learners at
    ``LEARNER_MB`` each, holding ``RUNS_PER_SESSION`` runs, fit in half the machine's memory
    (on this repository's 24 GiB machine: 48 learners, 384 runs)."""
    with open("/proc/meminfo") as f:
        total_mb = int(f.readline().split()[1]) // 1024  # "MemTotal: N kB"
    return _env_int("DDPG_LAB_MAX_RUNS", total_mb // 2 // LEARNER_MB * RUNS_PER_SESSION)


def max_runs_per_session() -> int:
    """Runs one learner (one browser session) may hold: ``DDPG_LAB_MAX_RUNS_PER_SESSION``."""
    return _env_int("DDPG_LAB_MAX_RUNS_PER_SESSION", RUNS_PER_SESSION)


# ---------------------------------------------------------------- the page's side
class RemoteRun:
    """One job in one worker process, as the page sees it."""

    def __init__(self, pool: Pool, worker: _Worker, run_id: int, owner: Hashable) -> None:
        self.pool, self.worker, self.run_id, self.owner = pool, worker, run_id, owner
        self.closed = False

    # Each message is answered at once (``RemoteError`` with the worker's message,
    # ``WorkerGoneError``, or ``TimeoutError`` after ``CALL_TIMEOUT_S``), but for
    # ``start_and_wait``'s, whose future resolves once the job stops.
    def start(self) -> None:
        """Train the job, chunk after chunk in its worker's turns, until paused or done."""
        self._call("start")

    def start_and_wait(self) -> Future:
        """Start the job; the future resolves once it stops (finished, paused, failed)."""
        return self.worker.call(self.run_id, "start", True, prompt=False)

    def pause(self) -> None:
        """Stop after the current chunk, then ``job.pause()``."""
        self._call("pause")

    def sync(self, since: Any = None, watched: bool = True) -> Sync:
        """The job's state and ``snapshot_fn(job, since)``; ``watched``: its page is
        looking (a run that no page watches for ``ORPHAN_S`` is passed over)."""
        return self._call("sync", since, watched)

    def apply(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(job, *args)`` in the worker (``fn`` pickles: a module-level function)."""
        return self._call("apply", fn, *args)

    def _call(self, op: str, *args: Any) -> Any:
        return self.worker.call(self.run_id, op, *args).result(CALL_TIMEOUT_S)

    def close(self) -> None:
        """Forget the job (without waiting for the worker); again does nothing."""
        if self.closed:
            return
        self.closed = True
        self.pool.closed(self)
        with contextlib.suppress(WorkerGoneError):
            self.worker.call(self.run_id, "drop")


class Pool:
    """``size`` worker processes, started when first needed and replaced when they die or
    stop answering (a watchdog thread, started with the first worker)."""

    def __init__(self, size: int, slice_s: float = SLICE_S) -> None:
        self._workers: list[_Worker | None] = [None] * size
        self.slice_s = slice_s
        self._lock = threading.Lock()
        self._ids = itertools.count()
        self._owned: Counter[Hashable] = Counter()  # open runs per owner (learner)
        self._closing = threading.Event()
        self._watchdog: threading.Thread | None = None
        self._to_close: queue.SimpleQueue[RemoteRun] = queue.SimpleQueue()

    def open(
        self, build: Build, config: Any, snapshot_fn: SnapshotFn, owner: Hashable = None
    ) -> RemoteRun:
        """Build a job with ``build(config)`` in the worker with the shortest queue; its
        syncs answer with ``snapshot_fn(job, since)``. ``owner`` (a learner's session) is
        counted against the caps: ``ServerFullError`` says which was reached."""
        with self._lock:
            self._check_caps(owner)
            worker = self._least_busy()
            worker.runs += 1
            self._owned[owner] += 1
            if self._watchdog is None:
                self._watchdog = threading.Thread(target=self._watch, name="ddpg-lab-watchdog",
                                                  daemon=True)  # fmt: skip
                self._watchdog.start()
        run = RemoteRun(self, worker, next(self._ids), owner)
        try:
            run._call("build", build, config, snapshot_fn)
        except Exception:
            run.close()
            raise
        return run

    def closed(self, run: RemoteRun) -> None:
        with self._lock:
            run.worker.runs -= 1
            self._owned[run.owner] -= 1

    def owned(self) -> int:
        """Runs that learners hold now (the server's own jobs are not counted)."""
        return sum(n for owner, n in self._owned.items() if owner is not None)

    def close(self) -> None:
        """End every worker (their jobs with them) and the watchdog."""
        self._closing.set()
        for worker in self.workers():
            worker.closing = True
            worker.process.terminate()
            worker.process.wait(timeout=10)

    def workers(self) -> list[_Worker]:
        """The live workers (for tests and benches)."""
        return [w for w in self._workers if w is not None and w.alive]

    def _check_caps(self, owner: Hashable) -> None:
        if owner is None:
            return
        if self._owned[owner] >= max_runs_per_session():
            raise ServerFullError(
                f"you already have {self._owned[owner]} agents training on this server, the "
                "most one learner may hold: press Reset on a lesson you have finished to free one"
            )
        if self.owned() >= max_runs():
            raise ServerFullError(
                f"the class server is full: it holds {self.owned()} agents, the most its memory "
                "allows (DDPG_LAB_MAX_RUNS). Try again when a classmate has finished"
            )

    def start(self) -> None:
        """Start the worker processes not running yet (without waiting for them): a page that
        may train soon calls it, so that its first Train finds them ready, not importing."""
        with self._lock:
            self._started()

    def _started(self) -> list[_Worker]:
        for i, worker in enumerate(self._workers):
            if worker is None or not worker.alive:
                self._workers[i] = _Worker(self.slice_s)
        return self._workers

    def _least_busy(self) -> _Worker:
        return min(self._started(), key=lambda w: (w.late() > PING_S, w.busy, w.runs))

    def close_later(self, run: RemoteRun) -> None:
        """Close ``run`` from the watchdog's thread: for a finalizer, which may run inside
        any code of any thread (one holding this pool's or a worker's lock, say)."""
        self._to_close.put(run)

    def close_pending(self) -> None:
        """Close the runs that finalizers handed over (the watchdog does, every PING_S)."""
        while True:
            try:
                run = self._to_close.get_nowait()
            except queue.Empty:
                return
            run.close()

    def _watch(self) -> None:
        """Close what finalizers handed over, ping every worker that has runs, kill one
        that is stuck (see the module)."""
        while not self._closing.wait(PING_S):
            try:
                self.close_pending()
                for worker in self.workers():
                    if worker.stuck():
                        worker.kill_stuck()
                    elif worker.runs:
                        worker.ping()
            except Exception:  # the watchdog must outlive anything one worker does
                _LOG.exception("trainer pool watchdog")


def follow(runs: Sequence[RemoteRun], stopped: Sequence[Future],
           report: Callable[[list[Sync]], None], poll_s: float = 0.25) -> list[Sync]:  # fmt: skip
    """Sync ``runs`` until each has stopped (``stopped``: their ``start_and_wait``
    futures), and return their last states, each synced after its job had stopped.
    Meanwhile ``report(states)`` after every round of syncs, a round each ``poll_s`` and as
    soon as a job stops (the syncs also keep the runs from being passed over as orphans).
    ``RuntimeError`` with the worker's message if a job failed."""
    while True:
        done = [future.done() for future in stopped]  # before the syncs: final answers then
        states = [run.sync() for run in runs]
        failed = [state.error for state in states if state.error]
        if failed:
            raise RuntimeError(failed[0].removeprefix("Training stopped: "))
        if all(done):
            return states
        report(states)
        waiting = [future for future, d in zip(stopped, done, strict=True) if not d]
        futures.wait(waiting, poll_s, futures.FIRST_COMPLETED)


def complete(
    build: Build, config: Any, snapshot_fn: SnapshotFn,
    progress: Callable[[Any], None] | None = None, owner: Hashable = None,
    poll_s: float = 0.25,
) -> Any:  # fmt: skip
    """Run one job in the default pool to its end and return its last snapshot, calling
    ``progress(snapshot)`` every ``poll_s`` meanwhile (``follow``). ``RuntimeError`` with
    the worker's message if it failed."""
    run = default_pool().open(build, config, snapshot_fn, owner)
    try:
        report = (lambda states: progress(states[0].snap)) if progress else (lambda states: None)
        return follow([run], [run.start_and_wait()], report, poll_s)[0].snap
    finally:
        run.close()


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

    The process is ``python -m ddpg_core.serve.pool FD SLICE_S``: a fresh interpreter (no threads or
    locks inherited, and not the server's main module again, as multiprocessing's spawn
    would), talking over one end of a socket pair. It ends when its end of the pipe closes.
    """

    def __init__(self, slice_s: float) -> None:
        ours, theirs = socket.socketpair()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "ddpg_core.serve.pool", str(theirs.fileno()), str(slice_s)],
            pass_fds=(theirs.fileno(),), env=child_env(),
        )  # fmt: skip
        theirs.close()
        self.conn = Connection(ours.detach())
        self.runs = 0  # runs placed here
        self.load = 0  # runs that want to train here, as of the worker's last answer
        self._joining: set[int] = set()  # builds and starts sent, not yet answered
        self.alive = True
        self._ready_at: float | None = None  # when its loop started (imports done)
        self._pending: dict[int, Future] = {}
        self._prompt: dict[int, float] = {}  # calls to answer at once: when each was sent
        self._stuck = False
        self.closing = False  # ended on purpose (``Pool.close``): its end is no news
        self._cpu_mark: tuple[int, float] | None = None  # (oldest late call, its CPU then)
        self._ids = itertools.count()
        self._lock = threading.Lock()  # the state above; never held while the pipe blocks
        self._sending = threading.Lock()  # one message at a time on the pipe
        threading.Thread(target=self._read, name="ddpg-lab-pipe", daemon=True).start()

    def call(self, run_id: int, op: str, *args: Any, prompt: bool = True) -> Future:
        """Send ``op``; ``prompt``: the worker must answer between two chunks (not only once
        a job has stopped), and the watchdog holds it to that (a send that blocks because
        the worker reads nothing counts as waiting too)."""
        future: Future = Future()
        request = next(self._ids)
        message = pickle.dumps((request, run_id, op, args))
        with self._sending:
            with self._lock:
                if not self.alive:
                    raise self._gone()
                self._pending[request] = future
                if prompt:
                    self._prompt[request] = time.monotonic()
                if op in JOINING and prompt:
                    self._joining.add(request)
            try:
                self.conn.send_bytes(message)
            except OSError:  # it ended before the reader saw the pipe end
                self._died()
                raise self._gone() from None
        return future

    @property
    def busy(self) -> int:
        """Runs that want to train here, counting those on their way: the last answer's
        count is stale while builds and starts sent after it wait (a class pressing Train
        at once); routing by it alone piled such a class onto one worker, where some
        learners waited 40 s for a first turn (BENCHMARKS.md, "Safe to host")."""
        with self._lock:
            return self.load + len(self._joining)

    def _gone(self) -> WorkerGoneError:
        return WorkerGoneError(STUCK if self._stuck else ENDED)

    def late(self) -> float:
        """Seconds the oldest call that must be answered at once has waited since the
        worker's loop started (0: none, or it is still importing)."""
        with self._lock:
            oldest = min(self._prompt.values(), default=None)
        if oldest is None or self._ready_at is None:
            return 0.0
        return time.monotonic() - max(oldest, self._ready_at)

    def stuck(self) -> bool:
        """Late by ``WATCHDOG_S`` having computed for half of it since the watchdog first saw
        the call waiting, or late by ``HANG`` x ``WATCHDOG_S`` however little it computed."""
        late = self.late()
        with self._lock:
            oldest = min(self._prompt, default=None, key=self._prompt.__getitem__)
        if not late or oldest is None:
            self._cpu_mark = None
            return False
        cpu = _cpu_s(self.process.pid)
        if self._cpu_mark is None or self._cpu_mark[0] != oldest:
            self._cpu_mark = (oldest, cpu)
        computing = cpu - self._cpu_mark[1] >= WATCHDOG_S / 2
        return (late >= WATCHDOG_S and computing) or late >= HANG * WATCHDOG_S

    def ping(self) -> None:
        """Send a ping, unless one is on its way, or another message is being sent (that
        one's wait counts already)."""
        if self.late() == 0.0 and not self._sending.locked():
            with contextlib.suppress(WorkerGoneError):
                self.call(-1, "ping")

    def kill_stuck(self) -> None:
        _LOG.warning("trainer worker %s did not answer for %.0f s: killed", self.process.pid,
                     self.late())  # fmt: skip
        self._stuck = True
        self.process.kill()  # the reader thread then sees the pipe end

    def _read(self) -> None:
        try:
            while True:
                request, ok, value, load = pickle.loads(self.conn.recv_bytes())
                if request == _READY:
                    self._ready_at = time.monotonic()
                    continue
                with self._lock:
                    future = self._pending.pop(request)
                    self._prompt.pop(request, None)
                    self._joining.discard(request)
                    self.load = load
                if ok:
                    future.set_result(value)
                else:
                    future.set_exception(RemoteError(value))
        except Exception:  # the pipe ended (EOFError, OSError) or carried nonsense
            self._died()

    def _died(self) -> None:
        """The worker is gone (or its pipe unusable): end it, fail every call waiting on it."""
        with self._lock:
            if not self.alive:
                return
            self.alive = False
            pending, self._pending, self._prompt = self._pending, {}, {}
        with contextlib.suppress(OSError):
            self.conn.close()
        self.process.kill()  # if it still runs: nothing can reach it any more
        level = logging.INFO if self.closing else logging.WARNING
        _LOG.log(level, "trainer worker %s ended (%s)", self.process.pid, self.process.wait())
        for future in pending.values():
            future.set_exception(self._gone())


def child_env() -> dict[str, str]:
    """The environment of a child interpreter that imports this ``ddpg_core`` (whatever the
    current directory), with one allocator arena per thread kind (glibc's default reserves
    64 MB of address space per thread, which a child under ``RLIMIT_AS`` would pay)."""
    root = str(Path(__file__).resolve().parents[2])  # the directory that holds ddpg_core/
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path, "MALLOC_ARENA_MAX": "2"}


def _cpu_s(pid: int) -> float:
    """User and system CPU seconds the process has used (0 once it has gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# --------------------------------------------------------------- the worker's side
def serve(conn: Connection, slice_s: float = SLICE_S) -> None:
    """A worker process: answer messages and train, until the server's end of the pipe closes.

    It runs at a lower priority (``NICE``) than the web server, so that with every core
    training, the pages' drawing and the learners' clicks still get the CPU first.
    """
    import torch  # here, not at the top: importing the pool needs no torch

    import ddpg_core.trainer  # noqa: F401 - what builds need, before the watchdog looks
    from ddpg_core.nets import set_torch_threads

    os.nice(NICE)
    set_torch_threads(1)
    # A process's first optimiser imports torch._dynamo (about 1 s here): not in a job's turn.
    torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], fused=True)
    try:
        conn.send_bytes(pickle.dumps((_READY, True, None, 0)))
        _Server(conn, slice_s).loop()
    except (EOFError, OSError, KeyboardInterrupt):
        return


_LATER = object()  # an answer sent once the run stops (``start`` with ``wait``)
_READY = -1  # the first message of a worker: its imports are done, its loop starts


@dataclass
class _Run:
    job: Job
    snapshot_fn: SnapshotFn
    running: bool = False
    error: str = ""
    seen: float = field(default_factory=time.monotonic)  # its page's latest sync
    slice_s: float = 0.0  # training time in its current share
    waiting: list[int] = field(default_factory=list)  # requests answered when it stops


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
        """Running runs whose page is looking (or waiting for them to stop: a Step), in
        queue order (the head trains)."""
        now = time.monotonic()
        runs = self.runs
        return [i for i in self.queue if runs[i].waiting or now - runs[i].seen <= ORPHAN_S]

    def _train(self, trainable: list[int]) -> None:
        head = self.runs[trainable[0]]
        started = time.perf_counter()
        done = 0
        try:
            done = head.job.run(CHUNK_S)
        except Exception as err:  # the run stops with a message; the worker goes on
            _LOG.exception("training stopped")
            head.error = f"Training stopped: {err}"
        head.slice_s += time.perf_counter() - started
        if head.error or not done:  # failed, diverged, or finished
            self._stop(trainable[0])
        elif head.slice_s >= self.slice_s and len(trainable) > 1:
            head.slice_s = 0.0
            self.queue.remove(trainable[0])
            self.queue.append(trainable[0])

    def _stop(self, run_id: int) -> None:
        run = self.runs[run_id]
        run.running = False
        if run_id in self.queue:
            self.queue.remove(run_id)
        why = run.error.removeprefix("Training stopped: ")
        for request in run.waiting:
            self._send(request, not run.error, why or None)
        run.waiting = []

    def _position(self, run_id: int) -> int | None:
        trainable = self._trainable()
        return trainable.index(run_id) if run_id in trainable else None

    # -------------------------------------------------------------- messages
    def _answer(self, data: bytes) -> None:
        request, run_id, op, args = pickle.loads(data)
        try:
            answer = getattr(self, f"_do_{op}")(run_id, *args)
        except Exception as err:  # carried back to the caller as its message
            self._send(request, False, str(err) or type(err).__name__)
            return
        if answer is _LATER:
            self.runs[run_id].waiting.append(request)
        else:
            self._send(request, True, answer)

    def _send(self, request: int, ok: bool, value: Any) -> None:
        self.conn.send_bytes(pickle.dumps((request, ok, value, len(self._trainable()))))

    def _do_ping(self, run_id: int) -> None:
        return None

    def _do_build(self, run_id: int, build: Build, config: Any, snapshot_fn: SnapshotFn) -> None:
        self.runs[run_id] = _Run(build(config), snapshot_fn)

    def _do_drop(self, run_id: int) -> None:
        if run_id in self.runs:
            self.runs[run_id].error = "the run was closed"
            self._stop(run_id)
        self.runs.pop(run_id, None)

    def _do_start(self, run_id: int, wait: bool = False) -> object:
        run = self.runs[run_id]
        run.running, run.error, run.seen = True, "", time.monotonic()
        if run_id not in self.queue:
            self.queue.append(run_id)
        return _LATER if wait else None

    def _do_pause(self, run_id: int) -> None:
        self._stop(run_id)
        self.runs[run_id].job.pause()

    def _do_apply(self, run_id: int, fn: Callable[..., Any], *args: Any) -> Any:
        return fn(self.runs[run_id].job, *args)

    def _do_sync(self, run_id: int, since: Any, watched: bool) -> Sync:
        run = self.runs[run_id]
        if watched:
            run.seen = time.monotonic()
        position = self._position(run_id) if run.running else None
        snap = run.snapshot_fn(run.job, since)
        return Sync(snap, run.running, run.error, position, len(self._trainable()))


if __name__ == "__main__":  # run as the module itself, so its answers (a Sync) unpickle
    from ddpg_core.serve import pool

    pool.serve(Connection(int(sys.argv[1])), float(sys.argv[2]))
