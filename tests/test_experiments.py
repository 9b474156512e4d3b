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
    monkeypatch.setattr(arms, "_open", lambda *args: opened.append(_seeds(args[1])) or real(*args))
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
    assert opened == [[0, 1], [0, 1]]  # a batch of arm's seeds, then other's; same's: arm's
    assert again[same.label] == first[arm.label]
    assert again[other.label] != first[arm.label]
    for each_call in fractions:
        assert each_call == sorted(each_call) and each_call[-1] == 1.0
    assert fractions[1][0] >= 0.5  # half of the second call's runs were trained before


def _seeds(members) -> list[int]:
    return [seed for _, seed in members]


@pytest.mark.parametrize("algo", ["ddpg", "qlearning"])
def test_runs_train_in_the_workers_as_they_would_train_here(monkeypatch, algo):
    """DDPG's runs in a batch of the batched engine (ArmBatch), others alone (ArmRun)."""
    from ddpg_core.experiments import arms

    monkeypatch.setattr(arms, "_TRAINED", {})
    changes = dict(learning_starts=50, batch_size=16) if algo == "ddpg" else {}
    arm = arms.Arm("short", algo, changes)
    worker_runs = arms.train_arms([arm], (3, 4), 150, lambda f, _: None, eval_every=50)["short"]
    config = get_algo(algo).config(**changes)
    if algo == "ddpg":
        here = [arms.ArmBatch([(arm, 3), (arm, 4)], 150, 50, 5, False, [config] * 2)]
    else:
        here = [arms.ArmRun(arm, seed, 150, 50, 5, False, config) for seed in (3, 4)]
    for job in here:
        while job.run(budget_s=0.01):
            pass
    assert worker_runs == [run for job in here for run in job.results]
    assert [run.steps for run in worker_runs] == [150, 150]
    assert [len(run.last_eval) for run in worker_runs] == [5, 5]  # no wall-clock time


def test_an_arm_trains_to_the_same_numbers_beside_any_other_arm(monkeypatch):
    """A DDPG arm's seeds are one batch, whatever else the experiment trains, so a lesson's
    default gives every experiment the same runs (and its cached runs are those)."""
    from ddpg_core.experiments import arms

    base = arms.Arm("base", "ddpg", dict(learning_starts=50, batch_size=16))
    runs = []
    for other, first in ((dict(tau=1.0), True), (dict(sigma=0.0), False)):
        monkeypatch.setattr(arms, "_TRAINED", {})
        change = arms.Arm("change", "ddpg", dict(learning_starts=50, batch_size=16, **other))
        both = [base, change] if first else [change, base]  # base first, then second
        runs.append(arms.train_arms(both, range(10), 150, lambda f, _: None, eval_every=50))
    assert runs[0]["base"] == runs[1]["base"]


def _runs(*solved_steps):
    from ddpg_core.experiments.arms import SeedRun

    return [SeedRun(k, 6_000, step, -150.0, -150.0, False) for k, step in enumerate(solved_steps)]


def test_an_outcome_is_read_from_the_seeds_every_way_it_can_go():
    """Every seed about as fast (0); some seeds only, or every seed much more slowly (1); no
    seed (2), whatever the default did. The lessons of 4 and 6 read their outcomes so."""
    from ddpg_core.experiments.arms import outcome

    base = _runs(1_500, 2_000, 2_000)
    assert outcome(base, _runs(2_000, 3_000, 4_000), 6_000) == 0  # median 3,000 <= 2 x 2,000
    assert outcome(base, _runs(5_000, 5_500, 4_500), 6_000) == 1  # every seed, much slower
    assert outcome(base, _runs(2_000, None, 1_500), 6_000) == 1  # some seeds only
    assert outcome(base, _runs(None, None, None), 6_000) == 2
    assert outcome(_runs(None, None, None), _runs(None, None, None), 6_000) == 2


def test_a_fixed_budget_run_says_how_many_evaluations_after_its_first_solve_stayed_solved():
    """A run that solves at 1,000 and then loses it twice: 2 of its 4 later evaluations
    held; one that never solved, or stopped at its solve, has none to count."""
    from ddpg_core.experiments.arms import SeedRun, stability_rows, stability_sentence

    curve = ((500, -600.0), (1_000, -180.0), (1_500, -250.0), (2_000, -150.0),
             (2_500, -300.0), (3_000, -120.0))  # fmt: skip
    lost = SeedRun(0, 3_000, 1_000, -120.0, -120.0, False, returns=curve)
    never = SeedRun(1, 3_000, None, -700.0, -500.0, False, returns=((3_000, -700.0),))
    stopped = SeedRun(2, 1_000, 1_000, -190.0, -190.0, False, returns=curve[:2])
    assert lost.held(-200) == (2, 4) and never.held(-200) == (0, 0) == stopped.held(-200)
    gone = SeedRun(3, 1_700, 1_000, -250.0, -180.0, True, returns=curve[:3])  # then diverged
    assert gone.held(-200) == (0, 2)  # its one later evaluation lost it, and so did diverging
    text = stability_sentence("τ = 1", [lost, never, stopped], 3_000, -200)
    assert text.startswith("τ = 1: 2 of 3 seeds solved within 3,000 steps (at 1,000 and 1,000)")
    assert "2 of 4 stayed at or above −200" in text and "IQM −337 [" in text  # 3: none trimmed
    rows = stability_rows("τ = 1", [lost, never], -200)
    assert [r["stayed solved after it"] for r in rows] == ["2 of 4", "—"]
    assert [r["first solved at"] for r in rows] == ["1,000", "—"]


def test_the_hard_copy_outcome_names_the_copy_periods_that_did_as_well():
    from ddpg_core.experiments.ddpg import copy_outcome

    base, fine, short = _runs(1_500, 2_000), _runs(2_000, 2_500), _runs(None, 5_500)
    assert copy_outcome(base, [fine, fine, fine]) == 0
    assert copy_outcome(base, [fine, fine, short]) == 1  # the measured case
    assert copy_outcome(base, [fine, short, short]) == 2
    assert copy_outcome(base, [fine, short, fine]) == 2  # the middle one falls short
    assert copy_outcome(base, [short, fine, fine]) == 3


def _evals(*returns: float) -> list[dict]:
    return [{"step": 100 * (i + 1), "return_mean": r, "wall_s": 0.0} for i, r in enumerate(returns)]


@pytest.mark.parametrize(
    ("returns", "diverged_at", "stop", "want"),
    [((-900, -150, -120), None, True, (200, 200, False, -150)),  # ends at its solve
     ((-900, -150, -120), None, False, (1_000, 200, False, -120)),  # trains to the end
     ((-900, -150), 250, True, (200, 200, False, -150)),  # solved first: no divergence
     ((-900, -150), 250, False, (250, 200, True, -150)),  # solved, then diverged
     ((-900, -800), 250, True, (250, None, True, -800))],  # diverged unsolved
)  # fmt: skip
def test_a_batched_run_is_the_seed_run_a_single_trainer_would_report(returns, diverged_at, stop,
                                                                     want):  # fmt: skip
    """(steps, solved_step, diverged, final_return) as ``ArmRun`` has them from its Trainer:
    stopping at the solve, or training on to the budget or the divergence."""
    from ddpg_core.batched import AgentRun
    from ddpg_core.experiments import arms

    config = get_algo("ddpg").config()
    job = arms.ArmBatch([(arms.Arm("d", "ddpg"), 0), (arms.Arm("d", "ddpg"), 1)], 1_000, 100,
                        1, stop, [config] * 2)  # fmt: skip
    run = job._seed_run(AgentRun(config, 0, _evals(*returns), diverged_at))
    assert (run.steps, run.solved_step, run.diverged, run.final_return) == want
    assert run.last_eval["return_mean"] == want[3] and "wall_s" not in run.last_eval


def test_a_batch_ends_each_run_at_its_first_solved_evaluation_and_stops_when_all_have(monkeypatch):
    from ddpg_core.evaluation import first_reaching
    from ddpg_core.experiments import arms

    # every evaluation counts as solved when the line is -1e9: each run ends at its first
    monkeypatch.setattr(arms, "first_solved", lambda evals, env_id: first_reaching(evals, -1e9))
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    config = get_algo("ddpg").config(**arm.changes)
    job = arms.ArmBatch([(arm, 0), (arm, 1)], 1_000, 100, 2, True, [config] * 2)
    while job.run(budget_s=0.05):
        pass
    assert job.engine.steps == 100  # it stopped once both had ended, not at 1,000 steps
    assert [(r.steps, r.solved_step, r.diverged) for r in job.results] == [(100, 100, False)] * 2
    assert job.progress == [1_000, 1_000]


def test_a_run_that_fails_in_its_worker_stops_the_experiment_with_its_message(monkeypatch):
    from ddpg_core.experiments import arms

    monkeypatch.setattr(arms, "_TRAINED", {})
    bad = arms.Arm("no such env", "ddpg", env_id="NoSuchEnv-v0")
    with pytest.raises(RuntimeError, match="NoSuchEnv"):
        arms.train_arms([bad], (0,), 100, lambda f, _: None)


def test_learners_who_run_the_same_experiment_at_once_wait_for_the_same_runs(monkeypatch):
    from ddpg_core.experiments import arms

    opened, real = [], arms._open
    monkeypatch.setattr(arms, "_open", lambda *args: opened.append(_seeds(args[1])) or real(*args))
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
    assert opened == [[0]] and results["first"] == results["second"]
    assert not arms._FLIGHTS  # the last to leave closed the run


def test_an_experiment_returns_as_soon_as_its_jobs_stop_not_at_the_next_poll(monkeypatch):
    """The caller waits on each job's future (``start_and_wait``), with syncs every POLL_S
    for the progress bar only: with POLL_S an hour, it still returns once the runs end."""
    from ddpg_core.experiments import arms

    monkeypatch.setattr(arms, "POLL_S", 3_600.0)
    monkeypatch.setattr(arms, "_TRAINED", {})
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    results: list[dict] = []
    caller = threading.Thread(
        target=lambda: results.append(arms.train_arms([arm], (0, 1), 300, lambda f, _: None)),
        daemon=True,
    )
    caller.start()
    caller.join(timeout=120)  # a caller that slept through its poll would still be waiting
    assert results and [r.steps for r in results[0]["short"]] == [300, 300]
