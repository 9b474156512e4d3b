"""Slow tier: every guided experiment measures the outcome its lesson states, on its seeds."""

from __future__ import annotations

import pytest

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

    built = []
    real = arms.Trainer
    monkeypatch.setattr(arms, "Trainer", lambda *a, **k: built.append(a) or real(*a, **k))
    monkeypatch.setattr(arms, "_TRAINED", {})
    arm = arms.Arm("short", "ddpg", dict(learning_starts=50, batch_size=16))
    same = arms.Arm(
        "the same settings, named otherwise", "ddpg", dict(batch_size=16, learning_starts=50)
    )
    other = arms.Arm("learning starts later", "ddpg", dict(learning_starts=60, batch_size=16))
    fractions: list[float] = []
    first = arms.train_arms([arm], (0, 1), 100, lambda f, _: fractions.append(f), eval_every=50)
    again = arms.train_arms(
        [same, other], (0, 1), 100, lambda f, _: fractions.append(f), eval_every=50
    )
    assert len(built) == 4  # seeds 0 and 1 of arm, then of other; same's came from arm's
    assert again[same.label] == first[arm.label]
    assert again[other.label] != first[arm.label]
    assert fractions[-1] == 1.0
