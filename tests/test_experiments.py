"""Slow tier: every guided experiment measures the outcome its lesson states, on its seeds."""

from __future__ import annotations

import threading
import time

import pytest

from ddpg_core.agents import get_algo
from ddpg_core.experiments import registry

EXPERIMENTS = [e for lesson in registry().values() for e in lesson]


@pytest.mark.slow
@pytest.mark.parametrize("exp", EXPERIMENTS, ids=lambda e: e.key)
def test_experiment_measures_its_stated_outcome(exp):
    fractions: list[float] = []
    result = exp.run(lambda fraction, text: fractions.append(fraction))
    assert result.outcome == exp.expected, result.measured
    assert result.measured and result.why
    assert fractions == sorted(fractions) and fractions[-1] == 1.0  # progress only goes forward


def test_a_run_trained_before_in_this_process_is_not_trained_again(monkeypatch):
    from ddpg_core.experiments import arms

    opened, real = [], arms._open
    monkeypatch.setattr(arms, "_open", lambda *args: opened.append(args[1]) or real(*args))
    monkeypatch.setattr(arms, "_TRAINED", {})
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    same = arms.Arm(
        "the same settings, named otherwise", "ddpg", dict(batch_size=16, learning_starts=50)
    )
    other = arms.Arm("learning starts later", "ddpg", dict(learning_starts=60, batch_size=16))
    fractions: tuple[list[float], list[float]] = ([], [])
    first = arms.train_arms([arm], (0, 1), 100, lambda f, _: fractions[0].append(f), eval_every=50)
    again = arms.train_arms(
        [same, other], (0, 1), 100, lambda f, _: fractions[1].append(f), eval_every=50
    )
    assert opened == [0, 1, 0, 1]  # seeds 0 and 1 of arm, then of other; same's came from arm's
    assert again[same.label] == first[arm.label]
    assert again[other.label] != first[arm.label]
    for each_call in fractions:
        assert each_call == sorted(each_call) and each_call[-1] == 1.0
    assert fractions[1][0] >= 0.5  # half of the second call's runs were trained before


def test_runs_train_in_the_workers_as_they_would_train_here(monkeypatch):
    from ddpg_core.experiments import arms

    monkeypatch.setattr(arms, "_TRAINED", {})
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    [worker_run] = arms.train_arms([arm], (3,), 150, lambda f, _: None, eval_every=50)["short"]
    here = arms.ArmRun(arm, 3, 150, 50, 5, False, get_algo("ddpg").config(**arm.changes))
    while here.run(budget_s=0.01):
        pass
    assert worker_run == here.result and worker_run.steps == 150


def test_a_run_that_fails_in_its_worker_stops_the_experiment_with_its_message(monkeypatch):
    from ddpg_core.experiments import arms

    monkeypatch.setattr(arms, "_TRAINED", {})
    bad = arms.Arm("no such env", "ddpg", env_id="NoSuchEnv-v0")
    with pytest.raises(RuntimeError, match="NoSuchEnv"):
        arms.train_arms([bad], (0,), 100, lambda f, _: None)


def test_learners_who_run_the_same_experiment_at_once_wait_for_the_same_runs(monkeypatch):
    from ddpg_core.experiments import arms

    opened, real = [], arms._open
    monkeypatch.setattr(arms, "_open", lambda *args: opened.append(args[1]) or real(*args))
    monkeypatch.setattr(arms, "_TRAINED", {})
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    results: dict[str, dict] = {}

    def learner(name: str) -> None:
        results[name] = arms.train_arms([arm], (0,), 1_500, lambda f, _: None, eval_every=500)

    first = threading.Thread(target=learner, args=("first",))
    first.start()
    deadline = time.monotonic() + 60
    while not arms._FLIGHTS and time.monotonic() < deadline:
        time.sleep(0.01)
    assert arms._FLIGHTS and not arms._TRAINED  # the first learner's run trains now
    learner("second")
    first.join(timeout=120)
    assert opened == [0] and results["first"] == results["second"]
    assert not arms._FLIGHTS  # the last to leave closed the run
