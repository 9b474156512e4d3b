"""One live run: a job in a worker process (``ddpg_core.serve.pool``) and the page's view of it.

::

    run = LiveRun(config, owner=session_id)
    run.rebuild(build)                  # the page's view of build(config); no worker yet
    run.start(connected)                # Train: the job is built in a worker, and trains
    with run.turn() as view:            # the page's turn: the view, brought up to date
        draw(view)
    run.set_config(config)              # live knobs: the next chunk trains with them
    run.step(200); run.pause(); run.reset(build)

``build`` must pickle (``functools.partial(Trainer, ...)``): the worker calls it. The page
draws from its view (``snapshot.TrainerView``, ``compare.ComparisonView``), so drawing never
waits for training and training never waits for a drawing. Until the first Train or Step the
view is all there is (a fresh view is what the worker would build, step 0); so a learner who
only reads a page holds no worker's memory. The worker passes over a run whose page has not
synced for ``pool.ORPHAN_S`` seconds, and ``position`` says how many runs are ahead of this
one for its worker's core (0: training now; None: not training). When anything fails (the
class server is full, the worker ended or stopped answering), ``error`` says why and the run
pauses. Nothing here imports Streamlit.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import weakref
from collections.abc import Callable, Hashable, Iterator
from functools import partial
from typing import Any, NamedTuple

from ddpg_core.checkpoint import checkpoint_bytes
from ddpg_core.serve import snapshot
from ddpg_core.serve.pool import Build, RemoteRun, SnapshotFn, WorkerGoneError, default_pool
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import Trainer

_LOG = logging.getLogger(__name__)
SYNC_S = 0.1  # drawings closer together than this share one sync with the worker
PRESENT_S = 20.0  # a run whose page synced this recently counts as a learner present
STEP_WAIT_S = 300.0  # a Step that has not finished in this long (a busy class) pauses
_RUNS: weakref.WeakSet[LiveRun] = weakref.WeakSet()  # every live run of this server

Connected = Callable[[], bool]


class Mirror(NamedTuple):
    """How a page keeps its view of one kind of job: how the view is made from the page's
    recipe and config (``view``), what it holds (``mark``), how a delta is applied
    (``apply``), the worker's side (``remote``, picklable), the job's recipe made from the
    page's (``job``), and how the view takes live knobs before the job exists
    (``reconfigure``; None: any change of config is a new run)."""

    view: Callable[[Build, Any], Any]
    mark: Callable[[Any], Any]
    apply: Callable[[Any, Any], None]
    remote: SnapshotFn
    job: Callable[[Build], Build]
    reconfigure: Callable[[Any, Any], None] | None = None


def _trainer_view(build: Build, config: Any) -> TrainerView:
    return TrainerView(build(config))


TRAINER = Mirror(_trainer_view, snapshot.mark, snapshot.apply, snapshot.job_snapshot,
                 snapshot.job, TrainerView.configure)  # fmt: skip


def _always() -> bool:
    return True


def _why(err: Exception) -> str:
    """What went wrong, in words, even for an exception without a message."""
    if isinstance(err, TimeoutError):
        return "the trainer did not answer in time; press Reset if it does not recover"
    return str(err) or type(err).__name__


def pages_present() -> int:
    """Runs of this server whose tab is connected and whose page synced in the last
    ``PRESENT_S`` seconds: the learners the server is drawing for."""
    now = time.monotonic()
    return sum(now - run._synced_at <= PRESENT_S and bool(run._connected()) for run in list(_RUNS))


class LiveRun:
    """One page's trainer (or other job) in one browser session, trained in a worker.

    ``config`` and ``settings`` are what the trainer was built from; ``running``,
    ``error``, ``position``, ``sharing`` and ``view`` (what the page draws) are as of the
    last sync. ``owner`` (the browser session) counts against the pool's caps.
    """

    def __init__(
        self, config: Any, settings: dict[str, Any] | None = None, mirror: Mirror = TRAINER,
        owner: Hashable = None,
    ) -> None:  # fmt: skip
        self.config, self.mirror, self.owner = config, mirror, owner
        self.settings: dict[str, Any] = dict(settings or {})
        self.running = False
        self.error = ""  # why the last build, chunk or drawing failed
        self.position: int | None = None
        self.sharing = 0  # runs taking turns on this run's worker (itself included)
        self._view: Any = None
        self._build: Build | None = None  # the job's recipe, for its first Train or Step
        self._remote: RemoteRun | None = None
        self._gone = False  # its worker ended: Reset builds a new run
        self._connected: Connected = _always
        self._synced_at = 0.0
        self._lock = threading.RLock()  # the view: one drawing or sync at a time
        _RUNS.add(self)
        default_pool().start()  # its worker is ready by the first Train (a fresh one imports)

    @property
    def view(self) -> Any:
        """The page's view of the job (None after a failed build)."""
        return self._view

    @property
    def alive(self) -> bool:
        """Whether the run can train (False after a failed build or a worker that ended:
        Reset builds a new one)."""
        return self._view is not None and not self._gone

    @property
    def in_worker(self) -> bool:
        """Whether a worker holds the run's job (after its first Train or Step)."""
        return self._remote is not None

    # ------------------------------------------------------------ the page's side
    @contextlib.contextmanager
    def turn(self) -> Iterator[Any]:
        """The view, brought up to date, held for the page while it draws."""
        with self._lock:
            if time.monotonic() - self._synced_at >= SYNC_S:
                self.sync()
            yield self._view

    def sync(self) -> None:
        """Bring the view, ``running``, ``error`` and ``position`` up to the worker's."""
        with self._lock:
            if self._remote is None or self._view is None:
                return
            watched = bool(self._connected())
            since = self.mirror.mark(self._view)
            state = self._call("Training stopped", RemoteRun.sync, since, watched)
            self._synced_at = time.monotonic()
            if state is None:
                return
            self.mirror.apply(self._view, state.snap)
            self.running, self.position, self.sharing = state.running, state.position, state.sharing
            self.error = state.error or self.error

    def start(self, connected: Connected = _always) -> None:
        """Train: the worker trains this run while its page keeps syncing."""
        self._connected, self.error = connected, ""
        if self._opened("Could not start training"):
            self.running = True
            self._call("Could not start training", RemoteRun.start)  # a failure pauses again

    def drawn(self, connected: Connected = _always) -> None:
        """The page is drawing: whether its tab is connected goes with the next sync."""
        self._connected = connected

    def pause(self) -> None:
        """The worker stops after its chunk; nothing is lost."""
        self.running = False
        self._call("Could not pause", RemoteRun.pause)
        self.sync()

    def step(self, steps: int) -> None:
        """Train exactly ``steps`` env steps (in the worker's fair turns), and wait for them."""
        self.error = ""
        if not self._opened("Could not train"):
            return
        self._call("Could not train", RemoteRun.apply, snapshot.set_steps, steps)
        if self.error or self._remote is None:
            return
        stopped = self.guard("Could not train", self._remote.start_and_wait)
        if stopped is None:
            return
        self.guard("Training stopped", partial(stopped.result, STEP_WAIT_S))
        if not stopped.done():  # a class so busy that the steps took their turns for minutes
            self.pause()
            self.error = (
                f"The class's trainers are busy: your {steps:,} steps did not finish within "
                f"{STEP_WAIT_S / 60:.0f} minutes, so the agent paused where it was. Press Step "
                "again."
            )
            return
        self.sync()

    def rebuild(self, build: Build) -> None:
        """A fresh view of ``build(self.config)``, paused; the old run is dropped."""
        view = partial(self.mirror.view, build, self.config)
        self._replace(build, view, "Could not build the agent")

    def reset(self, build: Build) -> None:
        """Pause and start again from a fresh trainer."""
        self.rebuild(build)

    def replace(self, build: Build, trainer: Trainer) -> None:
        """Put the trainer ``build(config)`` in the old one's place, paused; ``trainer`` is
        the same trainer built here (a loaded checkpoint), which the page's view is made of."""
        self._replace(build, partial(TrainerView, trainer), "Could not load the agent")

    def set_config(self, config: Any) -> None:
        """Hand live knobs to the job in one message: its next chunk trains with them. The
        view takes them at once, so the redraw that follows shows them without waiting
        for a sync (the worker's syncs report the knobs it will train with). Before the
        first Train there is no job yet: it is built with them."""
        if config == self.config:
            return
        if self._remote is not None:
            taken = self._call("Could not apply that setting", RemoteRun.apply, snapshot.configure,
                               config)  # fmt: skip
            if not taken:  # refused (the message is in ``error``): the run keeps its knobs
                return
            self._synced_at = time.monotonic()  # answered just now: this redraw needs no sync
        self.config = config
        with self._lock:
            if self._view is not None and self.mirror.reconfigure is not None:
                self.mirror.reconfigure(self._view, config)

    def apply(self, what: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(trainer, *args)`` in the worker (``fn`` pickles: a module-level function);
        then a sync. On failure, ``what`` and why in ``error``, and None."""
        if not self._opened(what):
            return None
        value = self._call(what, RemoteRun.apply, snapshot.on_trainer, fn, *args)
        self.sync()
        return value

    def checkpoint_bytes(self) -> bytes:
        """The trainer's checkpoint file: from its worker (optimiser state included), or,
        once that worker has gone or before there was one, from the page's view (its
        networks as last drawn, with a fresh optimiser)."""
        remote = self._remote
        if remote is not None:
            with contextlib.suppress(WorkerGoneError, TimeoutError):
                return remote.apply(snapshot.checkpoint_file)
        with self._lock:
            return checkpoint_bytes(self._view) if self._view is not None else b""

    def guard(self, what: str, action: Callable[[], Any]) -> Any:
        """``action()``; on any exception keep its message in ``error``, pause, return None."""
        try:
            return action()
        except WorkerGoneError as gone:  # the view stays on the page; Reset builds anew
            self._lost(gone)
        except Exception as err:  # the page boundary: a learner sees a message, not a traceback
            _LOG.exception("%s", what)
            self.error, self.running = f"{what}: {_why(err)}", False
        return None

    # ------------------------------------------------------------------ helpers
    def _call(self, what: str, message: Callable[..., Any], *args: Any) -> Any:
        """``message(remote, *args)``, one of ``RemoteRun``'s; on failure, the message in
        ``error``, paused, None."""
        if self._remote is None:
            return None
        try:
            return message(self._remote, *args)
        except WorkerGoneError as gone:
            self._lost(gone)
        except Exception as err:  # the page boundary: a learner sees a message, not a traceback
            _LOG.warning("%s: %r", what, err)
            self.error, self.running = f"{what}: {_why(err)}", False
        return None

    def _lost(self, gone: WorkerGoneError) -> None:
        if self._remote is not None:
            self._remote.close()  # its place in the caps is free again
        self._remote, self._gone = None, True
        self.running, self.error = False, f"Training stopped: {gone}"

    def _opened(self, what: str) -> bool:
        """Open the run's job in a worker, if not yet; False (and ``error``) if it cannot be."""
        with self._lock:
            if self._remote is None and self.alive and self._build is not None:
                build, remote = self.mirror.job(self._build), self.mirror.remote
                opened = partial(default_pool().open, build, self.config, remote, self.owner)
                self._remote = self.guard(what, opened)
                if self._remote is not None:  # closed when this run is collected, safely
                    weakref.finalize(self, self._remote.pool.close_later, self._remote)
                    self._synced_at = time.monotonic()
            return self._remote is not None

    def _replace(self, build: Build, view: Callable[[], Any], what: str) -> None:
        with self._lock:
            self._close()
            self.running, self.error, self.position, self._gone = False, "", None, False
            self._build = build
            self._view = self.guard(what, view)

    def _close(self) -> None:
        if self._remote is not None:
            self._remote.close()
            self._remote = None
