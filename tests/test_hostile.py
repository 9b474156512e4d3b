"""Hostile input (issue 27): every file, link and knob a learner can send is refused or
bounded, with a message, and the server keeps serving. Each case below failed on the
commit before its fix; ``bench/hostile.py`` prints each case's peak memory and time, and
fuzzes the same inputs harder. The cases, in the issue's order:

1-2. checkpoints that unpack or grow: refused before they take memory;
3.   a Compare link beyond a learner's limits: refused on the page; every job keeps its
     deadline after each env step and each evaluation;
4.   a worker that stops answering: killed and replaced, its learners told; routing by load;
5.   download after the worker died: the file comes from the page's copy;
6.   the CLI never imports a module a checkpoint names, and says what is wrong in one line;
7.   caps: no worker before Train, a most per server and per learner, in words;
8.   upload and toolbar settings of the server;
9.   lesson 2's planner plans in a worker;
10.  strings from a file are shown as text;
11.  network depth, an unreadable answer, the step cap;
12.  TD3's Step on both parities, with and without looking inside;
and the fuzzers: every page's link, and checkpoint files.
"""

from __future__ import annotations

import gc
import io
import os
import pickle
import re
import signal
import string
import threading
import time
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
import streamlit as st
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hs
from streamlit.testing.v1 import AppTest

from ddpg_core import cli
from ddpg_core.agents import get_algo
from ddpg_core.checkpoint import (
    CheckpointError,
    checkpoint_bytes,
    load_checkpoint,
    trainer_from_checkpoint,
)
from ddpg_core.compare import Comparison, ComparisonSpec
from ddpg_core.config import ConfigError
from ddpg_core.experiments.arms import Arm, ArmBatch, ArmRun
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import UpdateTracer, last_update
from ddpg_core.labs import mpc
from ddpg_core.serve import limits, pool, snapshot
from ddpg_core.serve.pool import Pool, WorkerGoneError
from ddpg_core.tabular.gridworld import MAX_CHARS, MAX_COLS
from ddpg_core.trainer import Trainer, recipe
from tests import hostile_jobs
from tests.test_app_links import NAMES

ROOT = Path(__file__).resolve().parent.parent
PAGES = ROOT / "pages"
DDPG_PAGE = str(PAGES / "9_ddpg.py")
QLEARN = recipe("qlearning", "Pendulum-v1", eval_every=10**6, eval_episodes=1)
BIG = 25_000_000  # float32 elements: 100 MB once unpacked or copied
OBS = np.random.default_rng(3).uniform(-1, 1, (16, 3)).astype(np.float32)


# --------------------------------------------------------------------- helpers
def _peak_mb(action) -> float:
    """How far the process's peak resident memory rose above its memory before ``action``."""
    Path("/proc/self/clear_refs").write_text("5")  # the peak (VmHWM) restarts from now
    before = _status("VmRSS")
    action()
    return (_status("VmHWM") - before) / 1024


def _status(field: str) -> int:
    line = next(
        x for x in Path("/proc/self/status").read_text().splitlines() if x.startswith(field)
    )
    return int(line.split()[1])


def _refused(data: bytes, says: str) -> float:
    """Load ``data`` as a page would; it must be refused saying ``says``. The peak's rise."""

    def load() -> None:
        with pytest.raises(CheckpointError, match=says):
            trainer_from_checkpoint(load_checkpoint(data))

    return _peak_mb(load)


@pytest.fixture(scope="module")
def trained() -> Trainer:
    config = get_algo("ddpg").config(learning_starts=20, batch_size=8)
    trainer = Trainer("ddpg", config, "Pendulum-v1", seed=1, eval_every=10**6, eval_episodes=1)
    trainer.run(steps=40)
    return trainer


@pytest.fixture(scope="module")
def payload(trained) -> dict:
    return load_checkpoint(checkpoint_bytes(trained))


def _saved(payload: dict) -> bytes:
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return buffer.getvalue()


def _with(payload: dict, path: tuple, value) -> dict:
    """A deep copy of ``payload`` with the entry at ``path`` set to ``value``."""
    out = pickle.loads(pickle.dumps(payload))
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def _deflated(data: bytes) -> bytes:
    """The same archive with every entry compressed (torch.load reads it all the same)."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, zin.read(info.filename), zipfile.ZIP_DEFLATED)
    return out.getvalue()


# ------------------------------------------------------ 1-2. files that blow up
def test_a_compressed_checkpoint_is_refused_before_it_unpacks(payload):
    bomb = _deflated(_saved(_with(payload, ("agent", "extra"), torch.zeros(BIG))))
    assert len(bomb) < 2**20  # 100 MB of zeros in well under 1 MB
    assert _refused(bomb, "compressed") < 20


def test_a_tensor_that_grows_when_copied_is_refused(payload):
    state = ("agent", "actor_opt", "state", 0, "exp_avg")
    grows = _saved(_with(payload, state, torch.zeros(1).expand(BIG)))  # 4 bytes stored
    assert len(grows) < 2**20
    assert _refused(grows, "laid out as a view") < 20


def test_optimiser_state_must_be_shaped_as_its_parameter(payload):
    state = ("agent", "actor_opt", "state", 0, "exp_avg")
    with pytest.raises(CheckpointError, match=r"has shape \(5, 5\), but its parameter has \(64, 3"):
        trainer_from_checkpoint(_with(payload, state, torch.zeros(5, 5)))


def test_every_entry_of_the_agent_is_checked_against_a_fresh_agent(payload):
    with pytest.raises(CheckpointError, match="does not have the entries of this agent"):
        trainer_from_checkpoint(_with(payload, ("agent", "hack"), {}))
    with pytest.raises(CheckpointError, match=r"should hold torch\.float32"):
        critic = ("agent", "critic", "joint.0.weight")
        trainer_from_checkpoint(_with(payload, critic, torch.zeros(64, 4, dtype=torch.float64)))


def test_the_upload_is_loaded_first_in_a_child_with_capped_memory(payload):
    from ddpg_core.checkpoint import check_in_child

    check_in_child(_saved(payload))  # a good file passes
    with pytest.raises(CheckpointError, match="compressed"):  # the child's reason comes back
        check_in_child(_deflated(_saved(payload)))
    # networks too large for the child's memory: the child dies of it, not this process
    wide = _with(payload, ("config", "hidden_sizes"), [2048, 2048])
    with pytest.raises(CheckpointError, match="more than the 50 MB"):
        check_in_child(_saved(wide), memory_mb=50)


def test_uploads_beyond_the_checks_at_once_wait_their_turn_and_are_told(payload, monkeypatch):
    from ddpg_core import checkpoint

    monkeypatch.setattr(checkpoint, "_CHECKING", threading.BoundedSemaphore(1))
    checkpoint._CHECKING.acquire()  # another learner's upload is being checked
    with pytest.raises(CheckpointError, match="busy checking other learners' files"):
        checkpoint.check_in_child(_saved(payload), timeout_s=0.2)


def test_settings_for_networks_larger_than_any_file_are_refused_before_building(payload):
    wide = _with(payload, ("config", "hidden_sizes"), [4096, 4096, 4096, 4096])
    assert _refused(_saved(wide), "networks of 384 MB, more than a checkpoint") < 20


# ------------------------------------------------------------ 3. budgets, limits
def _compare_page(query: dict[str, str]) -> AppTest:
    at = AppTest.from_file(str(PAGES / "10_compare.py"), default_timeout=60)
    at.query_params.update(query)
    return at.run()


def test_a_compare_link_beyond_a_learners_limits_is_refused_on_the_page():
    issue = "batch_size=4096,updates_per_step=16,learning_starts=0,hidden_sizes=4096"
    wide = _compare_page({"custom": issue, "seeds": "10", "steps": "20000"})
    heavy = _compare_page({"custom": "batch_size=2048,updates_per_step=16,hidden_sizes=1024"})
    cases = ((wide, "at most 1,024 units per layer"), (heavy, "s of a trainer per env step"))
    assert wide.error[0].value.startswith("This comparison cannot run on the class server: its")
    for at, says in cases:
        assert not at.exception
        assert [e.value for e in at.error if says in e.value], [e.value for e in at.error]
        assert "compare.train" not in {b.key for b in at.button}  # nothing to start


def test_a_prediction_link_beyond_its_work_limit_is_refused_when_run():
    """Lesson 4's comparison walks runs x episodes x the walk's expected length states: a
    link at every slider's maximum asks for 12 million; refused in words before one walk."""
    at = AppTest.from_file(str(PAGES / "4_monte_carlo_and_td.py"), default_timeout=60)
    at.query_params.update({"n_states": "21", "runs": "200", "episodes": "500"})
    at.run().button(key="td.compare").click().run()
    assert not at.exception
    assert [e.value for e in at.error if "at most 2,000,000 here" in e.value]
    assert "td.comparison" not in at.session_state


def test_lesson_6s_linear_knobs_at_their_limits_stay_bounded():
    """Lesson 6's linear section and Baird view at every linked maximum: 50 tilings, the
    longest Baird run with the largest α (it diverges, is stopped at the bound, and no
    number on the page is inf or nan); a run at its episode cap offers no more episodes."""
    at = AppTest.from_file(str(PAGES / "6_dqn.py"), default_timeout=120)
    at.query_params.update({"features": "tiles", "tilings": "50", "fa_alpha": "0.05",
                            "baird_steps": "20000", "baird_alpha": "0.02"})  # fmt: skip
    at.run()
    assert not at.exception and not at.sidebar.warning
    (table,) = [d.value for d in at.dataframe]
    assert table["diverged"].iloc[0].startswith("at step")
    shown = " ".join([m.value for m in at.markdown] + [*table.astype(str).to_numpy().ravel()])
    assert not re.search(r"\b(inf|nan)\b", shown, re.IGNORECASE)
    lab = at.session_state["dqn.fa.lab"]
    for errors in lab.errors.values():  # as if 4,950 episodes had run
        errors.extend([errors[0]] * 4_950)
    at.run()
    assert at.button(key="dqn.fa.run1000").disabled and at.button(key="dqn.fa.run100").disabled
    assert any("one run keeps 5,000" in c.value for c in at.caption)


def test_an_evaluation_whose_one_time_step_is_too_long_is_refused_by_name():
    """Many agents' many episodes step together in a batched evaluation: that time step is
    bounded as an env step is, and the message says which one it is."""
    configs = [get_algo("ddpg").config()] * 20
    limits.check_comparison(configs, "Pendulum-v1", 10)  # the page's own episodes fit
    with pytest.raises(limits.LimitError, match="one time step of its evaluation"):
        limits.check_comparison(configs, "Pendulum-v1", 1_000)


@pytest.mark.parametrize("first", ["9" * 150, "-1", "10001", "", "1@2", "0x10"])
def test_a_compare_link_to_seeds_out_of_range_is_refused_in_words(first):
    """A vs A's ``@N`` from a link: N is parsed and bounded before any seed is made."""
    at = _compare_page({"custom": f"ddpg@{first}"})
    assert not at.exception and not at.error
    [warned] = [w.value for w in at.warning if "could not be used" in w.value]
    assert "`custom=ddpg@" in warned and "comes the first seed" in warned, warned
    assert at.text_input(key="compare.custom").value == ""  # the link's value was not used


def test_the_compare_pages_own_largest_settings_fit_a_learners_limits():
    at = _compare_page({"variants": "paper,ddpg,online-targets,no-replay,ou", "seeds": "10",
                        "steps": "20000"})  # fmt: skip
    assert not at.exception and not at.error
    assert not at.button(key="compare.train").disabled


@pytest.mark.parametrize(
    ("layout", "says", "typed_says"),
    [("S" + "." * 10_000 + "G", f"longer than {MAX_CHARS} characters",
      f"{MAX_CHARS} cells long; at most {MAX_COLS}"),
     ("[x](https://evil.example)", "use only", "use only"),
     ("S/./././././././G", "1 to 8 rows; it has 9", "1 to 8 rows; it has 9"),
     ("S\u202e.G", "use only", "use only"),
     ("SG/.S", "exactly one start S; it has 2", "exactly one start S; it has 2")],
    ids=["10 kB", "markdown", "9 rows", "unicode", "two starts"],
)  # fmt: skip
def test_a_gridworld_layout_from_a_link_or_the_box_is_bounded_and_refused_in_words(
    layout, says, typed_says
):
    """Lesson 3's layout is text a learner sends: its size, rows and characters are checked
    before any array is built, from a link (a notice, the default grid) and typed in the
    box (cut to MAX_CHARS characters by the box; a message on the page, the last grid that
    worked)."""
    page = str(PAGES / "3_dynamic_programming.py")
    at = AppTest.from_file(page, default_timeout=60)
    at.query_params["layout"] = layout
    at.run()
    assert not at.exception
    [warned] = [w.value for w in at.sidebar.warning if "could not be used" in w.value]
    assert says in warned.replace("\\", ""), warned
    assert at.session_state["dp.world"].config.layout == at.text_area(key="dp.layout").value
    typed = AppTest.from_file(page, default_timeout=60).run()
    typed.text_area(key="dp.layout").set_value(layout).run()
    assert not typed.exception
    assert typed_says in typed.error[0].value and "keeps the last grid" in typed.error[0].value
    assert typed.session_state["dp.world"].n_states == 11  # the default grid's, still


def _work(comparison: Comparison) -> int:
    """Batches built, env steps of every batch (one per batched step, one per single
    trainer's step) and time steps of every batch's evaluations so far."""
    total = len(comparison._groups)
    for group in comparison._groups:
        if hasattr(group, "engine"):
            total += group.engine.steps + group.engine.eval_steps
        else:
            total += sum(t.steps for t in group.trainers)
    return total


def test_a_comparison_checks_its_deadline_after_every_env_step_and_evaluation_step():
    spec = ComparisonSpec("Pendulum-v1", ("ddpg", "batch_norm=true"), seeds=2, steps=4,
                          eval_every=2, eval_episodes=1)  # fmt: skip
    comparison, done = Comparison(spec), []
    while comparison.run(0.0):  # a budget already spent: each call does one unit of work
        done.append(_work(comparison))
    assert done == list(range(1, len(done) + 1)), done
    assert comparison.finished and comparison.steps == 4
    assert all(len(e) == 2 for e in comparison.evals.values())  # at steps 2 and 4


def test_every_job_does_one_env_step_when_its_budget_is_spent():
    trainer_job = snapshot.TrainerJob(QLEARN(get_algo("qlearning").config()))
    arm = ArmRun(Arm("q", "qlearning"), 0, 100, 50, 1, False, get_algo("qlearning").config())
    batch = ArmBatch([(Arm("d", "ddpg"), 0), (Arm("d", "ddpg"), 1)], 100, 50, 1, False,
                     [get_algo("ddpg").config()] * 2)  # fmt: skip
    planner = mpc.PlannerJob([mpc.Episode(mpc.MPCConfig("random", 5, 10))])
    jobs = ((trainer_job, lambda: trainer_job.trainer.steps), (arm, lambda: arm.trainer.steps),
            (batch, lambda: batch.engine.steps), (planner, lambda: planner._run.steps))  # fmt: skip
    for job, steps in jobs:
        assert job.run(0.0) == 1 and steps() == 1
        assert job.run(0.0) == 1 and steps() == 2


# ------------------------------------------------------------------ 4. the watchdog
@pytest.fixture
def quick_watchdog(monkeypatch):
    monkeypatch.setattr(pool, "WATCHDOG_S", 1.0)
    monkeypatch.setattr(pool, "PING_S", 0.2)


def test_a_worker_that_stops_answering_is_killed_and_its_learners_told(quick_watchdog):
    workers = Pool(1)
    try:
        learner = workers.open(snapshot.job(QLEARN), get_algo("qlearning").config(),
                               snapshot.job_snapshot, owner="a")  # fmt: skip
        stuck = workers.open(hostile_jobs.Sleeper, 60.0, hostile_jobs.nothing, owner="b")
        stuck.start()  # its first chunk never ends
        began, since = time.monotonic(), snapshot.mark(QLEARN(get_algo("qlearning").config()))
        with pytest.raises(WorkerGoneError, match="did not answer and was restarted: press Reset"):
            while time.monotonic() - began < 10:  # answered until the worker is in that chunk
                learner.sync(since, True)
        assert time.monotonic() - began < 10  # told within the watchdog's seconds, not 60
        fresh = workers.open(snapshot.job(QLEARN), get_algo("qlearning").config(),
                             snapshot.job_snapshot)  # fmt: skip
        assert fresh.worker is not learner.worker and fresh.worker.alive
    finally:
        workers.close()


def test_new_runs_go_to_the_worker_with_the_shortest_queue():
    workers = Pool(2)
    try:
        config = get_algo("qlearning").config()
        job, snap = snapshot.job(QLEARN), snapshot.job_snapshot
        training, paused = workers.open(job, config, snap), workers.open(job, config, snap)
        assert training.worker is not paused.worker
        training.start()  # its answer reports the queue: one run training there
        for _ in range(2):  # to the worker that trains nothing, though it holds more runs
            assert workers.open(job, config, snap).worker is paused.worker
    finally:
        workers.close()


def test_a_run_on_its_way_to_a_worker_counts_there_before_the_worker_answers():
    """A class pressing Train at once: builds sent to a worker that answers only between
    its chunks count there at once, so the next learner goes to the other worker (routing
    by the last answer's count alone piled a class onto one worker: in ws_load with 32
    learners, some waited the whole 40 s for a first turn)."""
    workers = Pool(2)
    try:
        config = get_algo("qlearning").config()
        job, snap = snapshot.job(QLEARN), snapshot.job_snapshot
        slow = workers.open(hostile_jobs.Sleeper, 1.0, hostile_jobs.nothing)
        slow.start()  # its worker now answers once a second
        quick = workers.open(job, config, snap)
        paused = workers.open(job, config, snap)  # beside ``quick``: 1 run there, 2 here
        quick.start()
        assert slow.worker is not quick.worker and paused.worker is quick.worker
        on_its_way = threading.Thread(target=workers.open, args=(job, config, snap))
        on_its_way.start()  # to the slow worker (fewer runs), waiting for its chunk to end
        time.sleep(0.2)
        assert workers.open(job, config, snap).worker is quick.worker
        on_its_way.join()
    finally:
        workers.close()


def test_a_step_that_outlasts_the_orphan_time_is_not_passed_over():
    workers = Pool(1)
    try:
        config = get_algo("ddpg").config()
        build = recipe("ddpg", "Pendulum-v1", eval_every=10**6, eval_episodes=1)
        run = workers.open(snapshot.job(build), config, snapshot.job_snapshot)
        run.apply(snapshot.set_steps, 3_000)  # several seconds, with no sync meanwhile
        run.start_and_wait().result(120)  # the page waits for its Step: never an orphan
        assert run.sync(snapshot.mark(build(config)), True).snap["steps"] == 3_000
    finally:
        workers.close()


def test_an_answer_the_page_cannot_read_ends_the_worker_not_its_pipe():
    workers = Pool(1)
    try:
        run = workers.open(snapshot.job(QLEARN), get_algo("qlearning").config(),
                           snapshot.job_snapshot)  # fmt: skip
        with pytest.raises(WorkerGoneError):
            run.worker.call(run.run_id, "apply", hostile_jobs.unreadable).result(10)
        with pytest.raises(WorkerGoneError):  # at once: the worker is known to be gone
            run.sync(None, True)
    finally:
        workers.close()


# ------------------------------------------------- 5. download after the worker died
def test_download_after_the_worker_died_gives_the_pages_agent(monkeypatch):
    made = []
    real = st.download_button
    spy = lambda *args, **kwargs: made.append(kwargs["data"]) or real(*args, **kwargs)  # noqa: E731
    monkeypatch.setattr(st, "download_button", spy)
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60).run()
    for _ in range(3):  # past the warm-up: the networks have learned
        at.button(key="ddpg.step").click().run()
    run = at.session_state["live_trainer.ddpg"]
    remote = run._remote
    os.kill(remote.worker.process.pid, signal.SIGKILL)
    time.sleep(0.5)
    at.run()  # the page finds the worker gone
    assert any("Press Reset" in e.value for e in at.error)
    assert remote.closed  # its place in the caps is free again
    data = made[-1]()
    restored = trainer_from_checkpoint(load_checkpoint(data))
    assert restored.steps == 0 and len(data) > 10_000
    np.testing.assert_array_equal(restored.agent.act_batch(OBS), run.view.agent.act_batch(OBS))


# ---------------------------------------------------------------------- 6. the CLI
def test_the_cli_never_imports_a_module_a_checkpoint_names(tmp_path, monkeypatch, payload, capsys):
    (tmp_path / "mymodule.py").write_text("open('ran', 'w').write('code from a checkpoint')\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "agent.pt").write_bytes(_saved(_with(payload, ("env_id",), "mymodule:Pendulum-v1")))
    assert cli.main(["eval", "--load", "agent.pt"]) == 2
    assert not (tmp_path / "ran").exists()
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is not one this course can run" in err


@pytest.mark.parametrize(
    ("path", "value", "says"),
    [(("agent", "hack"), {}, "does not have the entries"), (("hack",), 1, "unknown entries"),
     (("config", "hack"), 1, "unknown setting"), (("config", "tau"), "abc", "tau expects"),
     (("seed",), -1, "seed is not"), (("algo",), "evil", "unknown algorithm")],
)  # fmt: skip
def test_every_bad_entry_is_one_line_on_the_cli(tmp_path, payload, capsys, path, value, says):
    (tmp_path / "agent.pt").write_bytes(_saved(_with(payload, path, value)))
    assert cli.main(["eval", "--load", str(tmp_path / "agent.pt")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and says in err, err


# --------------------------------------------------------------------- 7. caps
def test_opening_a_page_builds_no_worker_trainer_until_train_or_step():
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60).run()
    run = at.session_state["live_trainer.ddpg"]
    assert run.view is not None and not run.in_worker  # it draws from its replica
    at.button(key="ddpg.step").click().run()
    assert run.in_worker and run.view.steps == 200


def test_the_pool_holds_at_most_its_caps_and_says_which(monkeypatch):
    monkeypatch.setenv("DDPG_LAB_MAX_RUNS", "2")
    monkeypatch.setenv("DDPG_LAB_MAX_RUNS_PER_SESSION", "1")
    workers = Pool(1)
    try:
        config = get_algo("qlearning").config()
        job, snap = snapshot.job(QLEARN), snapshot.job_snapshot
        first = workers.open(job, config, snap, owner="a")
        with pytest.raises(pool.ServerFullError, match="the most one learner may hold"):
            workers.open(job, config, snap, owner="a")
        workers.open(job, config, snap, owner="b")
        with pytest.raises(pool.ServerFullError, match="the class server is full"):
            workers.open(job, config, snap, owner="c")
        workers.open(job, config, snap)  # the server's own jobs (experiments) have no cap
        first.close()
        workers.open(job, config, snap, owner="c")
    finally:
        workers.close()


def test_a_full_server_is_a_message_on_the_page_and_train_works_once_there_is_room(monkeypatch):
    gc.collect()  # earlier tests' pages close their runs now, not during this test
    pool.default_pool().close_pending()
    monkeypatch.setenv("DDPG_LAB_MAX_RUNS", str(pool.default_pool().owned() + 1))
    other = pool.default_pool().open(snapshot.job(QLEARN), get_algo("qlearning").config(),
                                     snapshot.job_snapshot, owner="a classmate")  # fmt: skip
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60).run()
    at.button(key="ddpg.train").click().run()
    assert not at.exception
    assert any("the class server is full" in e.value for e in at.error), at.error
    other.close()
    at.button(key="ddpg.step").click().run()
    assert not at.error and at.session_state["live_trainer.ddpg"].view.steps == 200


# ------------------------------------------------------------ 8. server settings
def test_the_server_caps_uploads_and_shows_learners_no_developer_menu():
    config = tomllib.loads((ROOT / ".streamlit" / "config.toml").read_text())
    assert config["server"]["maxUploadSize"] == 50  # MB, as checkpoint.MAX_BYTES
    assert config["server"]["maxMessageSize"] <= 50
    assert config["client"]["toolbarMode"] == "viewer"


# ------------------------------------------------------------ 9. lesson 2's planner
def test_lesson_2s_planner_plans_in_a_worker_not_in_the_web_server(monkeypatch):
    from ddpg_core.labs.mpc import PendulumRun

    def not_here(self, torque=None):
        raise AssertionError("planned in the web server's process")

    at = AppTest.from_file(str(PAGES / "2_model_free_vs_model_based.py"), default_timeout=120)
    at.run()
    monkeypatch.setattr(PendulumRun, "step", not_here)  # a worker process is unaffected
    at.button(key="mb.evaluate").click().run()
    at.button(key="mb.sweep").click().run()
    assert not at.exception
    assert any("Mean return over the 5 starts" in m.value for m in at.markdown)
    assert len(at.dataframe) >= 2  # the five starts, and the horizons


# --------------------------------------------------------- 10. strings from a file
def _unescaped_marks(markdown: str) -> list[str]:
    """Markdown marks in ``markdown`` that are not escaped with a backslash."""
    marks, i = [], 0
    while i < len(markdown):
        if markdown[i] == "\\":
            i += 2
            continue
        if markdown[i] in string.punctuation:
            marks.append(markdown[i])
        i += 1
    return marks


def test_strings_from_a_file_are_shown_as_text(payload):
    link = "[Session expired: sign in again](https://evil.example/login)"
    data = _saved(_with(payload, ("env_id",), link))
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60).run()
    at.file_uploader(key="ddpg.upload").upload("![x](https://evil.example/x.png).pt", data).run()
    assert not at.exception
    (error,) = at.error
    assert "Session expired" in error.value and "evil" in error.value
    assert _unescaped_marks(error.value) == [], error.value
    read = error.value.replace("\\", "")  # Streamlit makes links of bare addresses too
    assert not re.search(r"https?://|www\.|\w@\w", read, re.IGNORECASE), read


# ------------------------------------------------------------------ 11. smaller
def test_a_network_has_at_most_four_hidden_layers():
    with pytest.raises(ConfigError, match="1 to 4 layer widths"):
        get_algo("ddpg").config(hidden_sizes=(4096,) * 1000)
    with pytest.raises(ConfigError, match="hidden_sizes expects"):  # a file's list, too long
        from ddpg_core.config import from_dict

        from_dict(get_algo("ddpg").config_cls, {"hidden_sizes": [4096] * 1000})


def test_train_stops_at_the_servers_step_cap_and_the_page_says_so(monkeypatch):
    monkeypatch.setattr(snapshot, "MAX_STEPS", 300)
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60).run()
    at.button(key="ddpg.train").click().run()
    run = at.session_state["live_trainer.ddpg"]
    deadline = time.monotonic() + 60
    while run.running or run.view.steps < 300:
        assert time.monotonic() < deadline, run.view.steps
        time.sleep(0.2)
        run.sync()
    at.run()
    assert run.view.steps == 300
    assert any("Training stopped at 300 env steps" in c.value for c in at.caption)
    assert at.button(key="ddpg.train").disabled and at.button(key="ddpg.step").disabled


# ------------------------------------------------------------------- 12. TD3's Step
@pytest.mark.parametrize("look_inside", [True, False])
def test_td3_steps_on_both_parities_of_its_delayed_actor(look_inside):
    config = get_algo("td3").config(learning_starts=10, batch_size=8, policy_delay=2)
    trainer = Trainer("td3", config, "Pendulum-v1", eval_every=12, eval_episodes=1,
                      callbacks=(Timeline, UpdateTracer) if look_inside else ())  # fmt: skip
    job = snapshot.TrainerJob(trainer)
    parities = set()
    for steps in (11, 1, 1, 1):  # the last update of each is an actor's turn, then not
        snapshot.set_steps(job, steps)
        while job.run(1.0):
            pass
        parities.add(trainer.agent.critic_updates % 2)
        job.pause()
    assert parities == {0, 1} and last_update(trainer) is None  # no TD3 update view
    if look_inside:
        timeline = trainer.callback(Timeline)
        assert len(timeline.snapshots) == 1  # its evaluation at step 12 was kept
        assert timeline.snapshots[0].weights["counters"]["critic_updates"] > 0


# ------------------------------------------------------------------ the fuzzers
VALUES = ("nan", "-1e308", "1e308", "-inf", "-1", "🙂" * 100 + "\u202e\u0000", "9" * 10_000,
          "[x](https://evil.example)", "../../etc/passwd", "")  # fmt: skip
HOSTILE = hs.one_of(
    hs.sampled_from([*VALUES, "0x10", " ", "1,2,3", "64-64-64-64-64", "mymodule:Pendulum-v1",
                     "<script>x</script>", "a" * 10_000, "true,false", "-0"]),
    hs.integers(-(10**30), 10**30).map(str),
    hs.floats(allow_nan=True, allow_infinity=True).map(repr),
    hs.text(max_size=40),
)  # fmt: skip
LINKED = {p.stem: sorted(NAMES.get(p.stem, ())) for p in PAGES.glob("*.py")}  # home: none


def _linked_page(page: str, link: dict[str, str]) -> AppTest:
    script = ROOT / "app.py" if page == "0_home" else PAGES / f"{page}.py"  # home: app.py's
    at = AppTest.from_file(str(script), default_timeout=120)
    at.query_params.update(link)
    at.run()
    assert not at.exception, (link, at.exception)
    assert at.title, link  # the page drew
    return at


@pytest.mark.parametrize("shift", range(len(VALUES)))
@pytest.mark.parametrize("page", sorted(LINKED))
def test_every_setting_of_every_page_takes_each_hostile_value(page, shift):
    """Every linked setting (and one the page does not know) gets each kind of hostile
    value once over the shifts: huge, negative, not a number, unicode, 10 kB, markup."""
    names = [*LINKED[page], "no_such_setting"]
    link = {name: VALUES[(i + shift) % len(VALUES)] for i, name in enumerate(names)}
    at = _linked_page(page, link)
    if LINKED[page]:  # a notice names what the link could not set (home has no settings)
        assert [w for w in at.sidebar.warning if "could not be used" in w.value], link


@pytest.mark.parametrize("page", sorted(LINKED))
@settings(
    max_examples=3,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=hs.data())
def test_any_link_to_a_page_ends_in_a_page_not_a_traceback(page, data):  # fmt: skip
    names = [*LINKED[page], "no_such_setting"]
    _linked_page(page, data.draw(hs.dictionaries(hs.sampled_from(names), HOSTILE, min_size=1,
                                                 max_size=4)))  # fmt: skip


def _mutated(good: bytes, how: str, where: int, value: int) -> bytes:
    where %= len(good)
    if how == "truncate":
        return good[:where]
    if how == "flip":
        return good[:where] + bytes([good[where] ^ (1 << value % 8)]) + good[where + 1 :]
    if how == "insert":
        return good[:where] + bytes([value % 256]) * (value % 64 + 1) + good[where:]
    return good[:where] + os.urandom(value % 64 + 1) + good[where + value % 64 + 1 :]


def _structured(payload: dict, how: str, value: int) -> bytes:
    path = [("agent", "actor", "body.0.weight"), ("agent", "critic_opt", "state", 1, "exp_avg"),
            ("agent", "actor_opt", "param_groups"), ("config", "hidden_sizes"), ("steps",),
            ("agent", "target_updates"), ("agent",), ("config",)][value % 8]  # fmt: skip
    replacement = {
        "shape": torch.zeros(value % 7 + 1, value % 5 + 1),
        "stride": torch.zeros(1).expand(value % 1000 + 2),
        "kind": ["a string", None, 3.5, [1, 2], {"x": 1}, True, -(2**70)][value % 7],
        "deep": [[[[[[[[[[value]]]]]]]]]] * 50,
    }[how]
    data = _saved(_with(payload, path, replacement))
    return _deflated(data) if value % 11 == 0 else data


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(how=hs.sampled_from(["truncate", "flip", "insert", "overwrite", "shape", "stride",
                            "kind", "deep"]),
       where=hs.integers(0, 2**31), value=hs.integers(0, 2**31))  # fmt: skip
def test_any_damaged_checkpoint_loads_or_is_refused_in_words(payload, how, where, value):
    good = _saved(payload)
    data = (_mutated(good, how, where, value) if how in ("truncate", "flip", "insert", "overwrite")
            else _structured(payload, how, value))  # fmt: skip
    try:
        trainer = trainer_from_checkpoint(load_checkpoint(data))
    except CheckpointError as err:
        assert str(err) and "\n" not in str(err)
        return
    trainer.run(steps=2)  # what loads, runs


def test_other_pickles_in_a_torch_file_are_refused(payload):
    for thing in (eval, os.system, re.compile("x"), np.zeros(3), type, {1, 2}, b"bytes"):
        with pytest.raises(CheckpointError):
            load_checkpoint(_saved(_with(payload, ("agent", "x"), thing)))
