"""One live run: a trainer in a worker process (``ddpg_core.pool``) and its replica here.

::

    run = LiveRun(config)
    run.rebuild(build)                  # build(config) in a worker, and a replica here
    run.start(connected)                # Train: the worker trains it, chunk after chunk
    with run.turn() as trainer:         # the page's turn: the replica, brought up to date
        draw(trainer)
    run.set_config(config)              # live knobs: the next chunk trains with them
    run.step(200); run.pause(); run.reset(build)

``build`` must pickle (``functools.partial(Trainer, ...)``): the worker calls it. The page
draws from the replica (``ddpg_core.snapshot``), so drawing never waits for training and
training never waits for a drawing. The worker passes over a run whose page has not
synced for ``pool.ORPHAN_S`` seconds, and ``position`` says how many runs are ahead of
this one for its worker's core (0: training now; None: not training). When anything
fails, ``error`` says why and the run pauses. Nothing here imports Streamlit.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import weakref
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

from ddpg_core import snapshot
from ddpg_core.pool import Build, RemoteRun, SnapshotFn, WorkerGoneError, default_pool
from ddpg_core.trainer import Trainer

_LOG = logging.getLogger(__name__)
SYNC_S = 0.1  # drawings closer together than this share one sync with the worker
PRESENT_S = 20.0  # a run whose page synced this recently counts as a learner present
_RUNS: weakref.WeakSet[LiveRun] = weakref.WeakSet()  # every live run of this server

Connected = Callable[[], bool]


class Mirror(NamedTuple):
    """How a page keeps its replica of a job: what it holds (``mark``), how a delta is
    applied (``apply``), and the worker's side (``remote``, picklable)."""

    mark: Callable[[Any], Any]
    apply: Callable[[Any, Any], None]
    remote: SnapshotFn


TRAINER = Mirror(snapshot.mark, snapshot.apply, snapshot.snapshot)


def _always() -> bool:
    return True


def pages_present() -> int:
    """Runs of this server whose tab is connected and whose page synced in the last
    ``PRESENT_S`` seconds: the learners the server is drawing for."""
    now = time.monotonic()
    return sum(now - run._synced_at <= PRESENT_S and bool(run._connected()) for run in list(_RUNS))


class LiveRun:
    """One page's trainer in one browser session, trained in a worker process.

    ``config`` and ``settings`` are what the trainer was built from; ``running``,
    ``error``, ``position``, ``sharing`` and ``trainer`` (the replica) are as of the last sync.
    """

    def __init__(
        self, config: Any, settings: dict[str, Any] | None = None, mirror: Mirror = TRAINER
    ) -> None:
        self.config, self.mirror = config, mirror
        self.settings: dict[str, Any] = dict(settings or {})
        self.running = False
        self.error = ""  # why the last build, chunk or drawing failed
        self.position: int | None = None
        self.sharing = 0  # runs taking turns on this run's worker (itself included)
        self._trainer: Trainer | None = None
        self._remote: RemoteRun | None = None
        self._connected: Connected = _always
        self._synced_at = 0.0
        self._lock = threading.RLock()  # the replica: one drawing or sync at a time
        _RUNS.add(self)

    @property
    def trainer(self) -> Trainer | None:
        return self._trainer

    @property
    def alive(self) -> bool:
        """Whether the run has a trainer in a worker (False after a failed build or a
        worker that ended: Reset builds a new one)."""
        return self._remote is not None

    # ------------------------------------------------------------ the page's side
    @contextlib.contextmanager
    def turn(self) -> Iterator[Trainer | None]:
        """The replica, brought up to date, held for the page while it draws."""
        with self._lock:
            if time.monotonic() - self._synced_at >= SYNC_S:
                self.sync()
            yield self._trainer

    def sync(self) -> None:
        """Bring the replica, ``running``, ``error`` and ``position`` up to the worker's."""
        with self._lock:
            if self._remote is None or self._trainer is None:
                return
            watched = bool(self._connected())
            since = self.mirror.mark(self._trainer)
            state = self._call("Training stopped", "sync", since, watched)
            self._synced_at = time.monotonic()
            if state is None:
                return
            self.mirror.apply(self._trainer, state["snap"])
            self.running, self.position = state["running"], state["position"]
            self.sharing = state["sharing"]
            self.error = state["error"] or self.error

    def start(self, connected: Connected = _always) -> None:
        """Train: the worker trains this run while its page keeps syncing."""
        self._connected, self.error = connected, ""
        self.running = self.alive
        self._call("Could not start training", "start")  # a failure pauses again

    def drawn(self, connected: Connected = _always) -> None:
        """The page is drawing: whether its tab is connected goes with the next sync."""
        self._connected = connected

    def pause(self) -> None:
        """The worker stops after its chunk; nothing is lost."""
        self.running = False
        self._call("Could not pause", "pause")
        self.sync()

    def step(self, steps: int) -> None:
        """Train exactly ``steps`` env steps, and wait for them."""
        self.error = ""
        self._call("Training stopped", "step", steps)
        self.sync()

    def rebuild(self, build: Build) -> None:
        """A fresh trainer from ``build(self.config)``, paused; the old one is dropped."""
        self._replace(build, lambda: build(self.config), "Could not start training")

    def reset(self, build: Build) -> None:
        """Pause and start again from a fresh trainer."""
        self.rebuild(build)

    def replace(self, build: Build, trainer: Trainer) -> None:
        """Put the trainer ``build(config)`` in the old one's place, paused; ``trainer`` is
        the same trainer built here (a loaded checkpoint), which becomes the replica."""
        self._replace(build, lambda: trainer, "Could not load the agent")

    def set_config(self, config: Any) -> None:
        """Hand live knobs to the trainer: the next chunk trains with them."""
        self.config = config
        if self._trainer is not None and self._trainer.config != config:
            self._call("Could not apply that setting", "config", config)
            self.sync()

    def apply(self, what: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(trainer, *args)`` in the worker (``fn`` pickles: a module-level function);
        then a sync. On failure, ``what`` and why in ``error``, and None."""
        value = self._call(what, "apply", fn, *args)
        self.sync()
        return value

    def checkpoint_bytes(self) -> bytes:
        """The trainer's checkpoint file (weights and optimiser state), from its worker."""
        return self._remote.call("checkpoint") if self._remote else b""

    def guard(self, what: str, action: Callable[[], Any]) -> Any:
        """``action()``; on any exception keep its message in ``error``, pause, return None."""
        try:
            return action()
        except Exception as err:  # the page boundary: a learner sees a message, not a traceback
            _LOG.exception("%s", what)
            self.error, self.running = f"{what}: {err}", False
            return None

    # ------------------------------------------------------------------ helpers
    def _call(self, what: str, op: str, *args: Any) -> Any:
        """``op`` in the worker; on failure, the message in ``error``, paused, None."""
        if self._remote is None:
            return None
        try:
            return self._remote.call(op, *args)
        except WorkerGoneError as gone:  # the replica stays on the page; Reset builds anew
            self._remote, self.running, self.error = None, False, f"Training stopped: {gone}"
        except Exception as err:  # the page boundary: a learner sees a message, not a traceback
            _LOG.warning("%s: %s", what, err)
            self.error, self.running = f"{what}: {err}", False
        return None

    def _replace(self, build: Build, replica: Callable[[], Trainer], what: str) -> None:
        with self._lock:
            self._close()
            self.running, self.error, self.position = False, "", None
            self._trainer = self.guard(what, replica)
            if self._trainer is None:
                return
            remote = self.mirror.remote
            self._remote = self.guard(what, lambda: default_pool().open(build, self.config, remote))
            if self._remote is None:
                self._trainer = None
                return
            weakref.finalize(self, self._remote.close)
            self._synced_at = time.monotonic()

    def _close(self) -> None:
        if self._remote is not None:
            self._remote.close()
            self._remote = None
