"""How sure a comparison over a few seeds can be: the statistics of Agarwal et al. (2021),
"Deep RL at the edge of the statistical precipice".

- **IQM**, the interquartile mean: the mean of the middle half of the runs
  (``scipy.stats.trim_mean(x, 0.25)``). One odd seed moves it less than the mean, and it
  uses more of the runs than the median.
- **A 95 % bootstrap interval** of a statistic: resample the runs with replacement many
  times (``scipy.stats.bootstrap``, percentile method, a fixed generator so the same runs
  give the same interval), and keep the middle 95 % of the statistic's values. It says how
  far the IQM could move on other seeds; it is not the spread of the runs themselves
  (Patterson et al., 2024), which a page shows as one dot per seed.
- **Probability of improvement** P(X > Y): the chance that a run of X ends above a run of
  Y (ties count a half), over every pair of their seeds; its interval resamples both
  sets of runs, each on its own. When the interval holds 1/2, these seeds cannot tell the
  two apart.

With a single run there is nothing to resample: its interval is None.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2_000  # bootstrap resamples: the interval's ends move by about 0.01 of its width
BATCH = 200  # resamples computed at once: P(X > Y) on 100 runs each holds 200 x 100 x 100


@dataclass(frozen=True)
class Estimate:
    """A statistic and its bootstrap interval (``low`` and ``high`` None: one run only)."""

    value: float
    low: float | None = None
    high: float | None = None

    def holds(self, x: float) -> bool:
        """Whether ``x`` lies in the interval (no interval: nothing is excluded)."""
        return self.low is None or self.low <= x <= self.high

    def to_dict(self) -> dict[str, float | None]:
        return {"value": self.value, "low": self.low, "high": self.high}


def iqm(values: Sequence[float] | np.ndarray, axis: int = -1) -> float | np.ndarray:
    """The interquartile mean: the mean of the middle 50 % of ``values``."""
    return stats.trim_mean(values, 0.25, axis=axis)


def improvement(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                axis: int = -1) -> float | np.ndarray:  # fmt: skip
    """P(X > Y) + P(X = Y) / 2 over every pair (x_i, y_j): the share of pairs that X wins."""
    x, y = np.moveaxis(np.asarray(x), axis, -1), np.moveaxis(np.asarray(y), axis, -1)
    wins = (x[..., :, None] > y[..., None, :]) + 0.5 * (x[..., :, None] == y[..., None, :])
    return wins.mean(axis=(-2, -1))


def iqm_estimate(values: Sequence[float]) -> Estimate:
    """The IQM of ``values`` with its 95 % bootstrap interval."""
    return _estimate(iqm, values)


def improvement_estimate(x: Sequence[float], y: Sequence[float]) -> Estimate:
    """P(X > Y) with its 95 % bootstrap interval (both sets of runs resampled)."""
    return _estimate(improvement, x, y)


def _estimate(statistic: Callable, *samples: Sequence[float]) -> Estimate:
    arrays = [np.asarray(s, dtype=float) for s in samples]
    value = float(statistic(*arrays))
    if min(len(a) for a in arrays) < 2:
        return Estimate(value)
    found = stats.bootstrap(
        arrays, statistic, n_resamples=RESAMPLES, batch=BATCH, confidence_level=CONFIDENCE,
        method="percentile", vectorized=True, rng=np.random.default_rng(0),
    )  # fmt: skip
    low, high = found.confidence_interval
    return Estimate(value, float(low), float(high))
