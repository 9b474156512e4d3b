"""Unit tests: the statistics of a comparison over seeds (``ddpg_core.stats``)."""

import math

import numpy as np
import pytest

from ddpg_core.stats import Estimate, improvement, improvement_estimate, iqm, iqm_estimate


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([1, 2, 3, 4, 100, 5, 6, 7]) == pytest.approx(4.5)  # (3 + 4 + 5 + 6) / 4
    assert iqm([10, 1, 3, 2]) == pytest.approx(2.5)  # (2 + 3) / 2
    assert iqm([-5.0]) == -5.0


def test_probability_of_improvement_counts_pairs_and_ties_a_half():
    assert improvement([3, 1], [2, 2]) == pytest.approx(0.5)  # 3 beats both 2s, 1 neither
    assert improvement([2], [2, 1]) == pytest.approx(0.75)  # a tie (1/2) and a win
    rng = np.random.default_rng(0)
    x, y = rng.integers(0, 4, 7), rng.integers(0, 4, 5)  # many ties
    assert improvement(x, y) + improvement(y, x) == pytest.approx(1.0)


def test_one_run_has_no_interval_and_the_same_runs_give_the_same_one():
    assert iqm_estimate([3.0]) == Estimate(3.0)
    runs = [-150.0, -160.0, -140.0, -900.0, -130.0]
    first, again = iqm_estimate(runs), iqm_estimate(runs)
    assert first == again and first.low <= first.value <= first.high
    assert iqm_estimate([2.0] * 4) == Estimate(2.0, 2.0, 2.0)
    assert improvement_estimate([1.0, 1.0], [1.0, 1.0]) == Estimate(0.5, 0.5, 0.5)


def _coverage(estimate, truth, draw, trials=300) -> float:
    return float(np.mean([estimate(*draw()).holds(truth) for _ in range(trials)]))


def test_the_iqm_interval_covers_the_true_iqm_about_95_percent_of_the_time():
    """Normal runs, 10 seeds: the true IQM is the mean, 0. A percentile bootstrap on 10
    runs covers a little less than its nominal 95 % (Efron and Tibshirani, ch. 13)."""
    rng = np.random.default_rng(1)
    covered = _coverage(iqm_estimate, 0.0, lambda: (rng.normal(0, 1, 10),))
    assert 0.85 <= covered <= 0.99, covered


def test_the_improvement_interval_covers_the_true_probability():
    """X ~ N(0.5, 1), Y ~ N(0, 1): P(X > Y) = Phi(0.5 / sqrt 2), 10 seeds each."""
    rng = np.random.default_rng(2)
    truth = 0.5 * (1 + math.erf(0.5 / math.sqrt(2) / math.sqrt(2)))
    covered = _coverage(improvement_estimate, truth,
                        lambda: (rng.normal(0.5, 1, 10), rng.normal(0, 1, 10)))  # fmt: skip
    assert 0.85 <= covered <= 0.99, covered


def test_two_sets_of_runs_from_one_distribution_are_usually_told_apart_by_nothing():
    """Henderson et al.'s trap, as a property: same variant, other seeds, 5 runs each; the
    interval of P(X > Y) holds 1/2 in most such pairs."""
    rng = np.random.default_rng(3)
    same = [improvement_estimate(rng.normal(0, 1, 5), rng.normal(0, 1, 5)).holds(0.5)
            for _ in range(200)]  # fmt: skip
    assert np.mean(same) >= 0.85
