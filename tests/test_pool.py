"""Trainers in worker processes (``ddpg_core.serve.pool``): same numbers, fair turns, failures."""

import dataclasses
import os
import pickle
import signal
import time
from concurrent.futures import Future

import numpy as np
import pytest

from ddpg_core.agents import get_algo
from ddpg_core.serve import snapshot
from ddpg_core.serve.live_run import LiveRun
from ddpg_core.serve.pool import (
    ORPHAN_S,
    Pool,
    RemoteError,
    Sync,
    WorkerGoneError,
    _Server,
    follow,
)
from ddpg_core.serve.snapshot import TrainerView, apply, job_snapshot, mark
from ddpg_core.trainer import recipe

DDPG = recipe("ddpg", "Pendulum-v1", seed=0)
QLEARN = recipe("qlearning", "Pendulum-v1", eval_every=10**6, eval_episodes=1)


def _open(pool, build, config):
    return pool.open(snapshot.job(build), config, job_snapshot)


def _step(run, steps: int) -> None:
    """The Step button: the job's target, then train until the worker says it stopped."""
    run.apply(snapshot.set_steps, steps)
    run.start_and_wait().result(60)


@pytest.fixture
def pool():
    pool = Pool(1, slice_s=0.3)
    yield pool
    pool.close()


def _synced(run, replica, watched=True):
    state = run.sync(mark(replica), watched)
    apply(replica, state.snap)
    return state


def _timeless(history: dict) -> dict:
    return history | {"evals": [e | {"wall_s": None} for e in history["evals"]]}


def test_a_trainer_in_a_worker_trains_what_it_would_train_here(pool):
    config = get_algo("ddpg").config()
    run = _open(pool, DDPG, config)
    _step(run, 700)
    replica, here = TrainerView(DDPG(config)), DDPG(config)
    _synced(run, replica)
    assert replica.steps == 700
    here.run(steps=700)
    assert _timeless(replica.history.to_dict()) == _timeless(here.history.to_dict())
    states = np.stack([here.obs, -here.obs])
    assert np.array_equal(replica.agent.act_batch(states), here.agent.act_batch(states))
    payload = run.apply(snapshot.checkpoint_file)  # optimiser state included
    assert payload[:4] == b"PK\x03\x04"


def test_runs_on_one_core_take_turns_and_each_knows_its_place(pool):
    config = get_algo("qlearning").config()
    runs = [_open(pool, QLEARN, config) for _ in range(3)]
    replicas = [TrainerView(QLEARN(config)) for _ in runs]
    for run in runs:
        run.start()
    first = [_synced(run, replica).position for run, replica in zip(runs, replicas, strict=True)]
    assert sorted(first) == [0, 1, 2]
    deadline = time.monotonic() + 3.0  # ten turns of 0.3 s
    while time.monotonic() < deadline:
        for run, replica in zip(runs, replicas, strict=True):
            _synced(run, replica)
        time.sleep(0.1)
    steps = sorted(replica.steps for replica in replicas)
    assert steps[0] >= 0.5 * steps[1] > 0, steps


def test_a_run_whose_page_stopped_syncing_is_passed_over_and_keeps_its_place(pool):
    config = get_algo("qlearning").config()
    run, replica = _open(pool, QLEARN, config), TrainerView(QLEARN(config))
    run.start()
    time.sleep(ORPHAN_S + 0.5)  # nobody syncs: the worker stops training it
    state = _synced(run, replica, watched=False)
    stopped = replica.steps
    time.sleep(0.5)
    assert _synced(run, replica, watched=False).snap["steps"] == stopped
    assert state.running and state.position is None
    _synced(run, replica)  # its page is back: it trains again
    time.sleep(0.5)
    assert _synced(run, replica).snap["steps"] > stopped


def test_a_failure_in_the_worker_comes_back_as_its_message(pool):
    with pytest.raises(RemoteError, match="NoSuchEnv"):
        _open(pool, recipe("ddpg", "NoSuchEnv-v0"), get_algo("ddpg").config())
    run = _open(pool, DDPG, get_algo("ddpg").config())  # the worker goes on
    _step(run, 10)
    assert run.sync(mark(DDPG(get_algo("ddpg").config())), True).snap["steps"] == 10


def test_a_killed_worker_fails_its_runs_and_a_fresh_one_takes_its_place(pool):
    config = get_algo("qlearning").config()
    run = _open(pool, QLEARN, config)
    pid = run.worker.process.pid
    os.kill(pid, signal.SIGKILL)
    with pytest.raises(WorkerGoneError, match=r"ended.*Reset"):
        for _ in range(50):  # until the pipe reports the end
            _step(run, 1)
            time.sleep(0.1)
    again = _open(pool, QLEARN, config)
    assert again.worker.process.pid != pid
    _step(again, 5)


class _Page:
    """A worker's pipe, in-process: the page's requests wait in ``inbox``."""

    def __init__(self, events: list[str]) -> None:
        self.events, self.inbox = events, []

    def poll(self, timeout: float) -> bool:
        return bool(self.inbox)

    def recv_bytes(self) -> bytes:
        return self.inbox.pop(0)

    def send_bytes(self, data: bytes) -> None:
        self.events.append(f"answer {pickle.loads(data)[0]}")


class _Job:
    """Trains in chunks; during its 2nd the page asks for a sync, and its 4th is its last."""

    def __init__(self, page: _Page) -> None:
        self.page, self.chunks = page, 0

    def run(self, budget_s: float) -> int:
        self.chunks += 1
        self.page.events.append("chunk")
        if self.chunks == 2:
            self.page.inbox.append(pickle.dumps((7, 0, "sync", ({}, True))))
        if self.chunks == 4:
            raise KeyboardInterrupt  # ends the worker's loop, as a signal would
        return 1


def test_the_worker_answers_a_page_between_two_chunks_of_training():
    events: list[str] = []
    page = _Page(events)
    server = _Server(page, slice_s=1.0)
    server._do_build(0, lambda config: _Job(page), None, lambda job, since: {})
    server._do_start(0)
    with pytest.raises(KeyboardInterrupt):
        server.loop()
    assert events == ["chunk", "chunk", "answer 7", "chunk", "chunk"]


def test_a_knob_moved_is_one_message_and_the_view_shows_it_before_the_worker_trains():
    """The τ slider: LiveRun.set_config sends one "apply" and no sync; the view has the
    new τ at once, and a later sync, before the worker's next chunk, still reports it."""
    config = get_algo("ddpg").config()
    run = LiveRun(config)
    run.rebuild(DDPG)
    run.step(10)  # the job exists in a worker now, paused
    calls, real = [], run._remote._call
    run._remote._call = lambda op, *args: calls.append(op) or real(op, *args)
    run.set_config(dataclasses.replace(config, tau=0.5))
    with run.turn() as view:  # the redraw after the slider moved
        assert view.config.tau == 0.5
    assert calls == ["apply"]
    run.sync()  # the worker has not trained since: τ = 0.5 is still only handed over
    assert run.view.config.tau == 0.5 and calls == ["apply", "sync"]
    wider = dataclasses.replace(config, tau=0.5, hidden_sizes=(32, 32))  # a new run's change
    run.set_config(wider)  # the worker refuses it: the page keeps the knobs it had
    assert run.config.tau == 0.5 and run.config.hidden_sizes == config.hidden_sizes
    assert run.view.config == run.config and "needs a new run" in run.error
    run.rebuild(DDPG)  # closes the job


def test_follow_syncs_a_job_once_more_when_it_stops_between_its_sync_and_the_wait():
    """The race of a job that finishes just after answering a sync: that sync is not its
    last word. ``follow`` returns only states synced after each job had stopped."""
    stopped, answers = Future(), iter(["training", "done"])

    class Run:
        def sync(self, since=None, watched=True):
            snap = next(answers)
            if snap == "training":
                stopped.set_result(None)  # it stops right after answering this sync
            return Sync(snap, snap == "training", "", 0, 1)

    reports = []
    states = follow([Run()], [stopped], reports.append, poll_s=3_600.0)
    assert [state.snap for state in states] == ["done"]
    assert [[state.snap for state in report] for report in reports] == [["training"]]


def test_follow_raises_the_workers_message_when_a_job_fails():
    stopped = Future()
    stopped.set_result(None)

    class Run:
        def sync(self, since=None, watched=True):
            return Sync(None, False, "Training stopped: the env exploded", None, 1)

    with pytest.raises(RuntimeError, match=r"^the env exploded$"):
        follow([Run()], [stopped], lambda states: None)
