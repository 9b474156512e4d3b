"""The Compare lesson's charts: returns over seeds with their spread, and steps to solve."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from ddpg_core.viz.figure import AXES, figure, scatter
from ddpg_core.viz.training import solve_line

PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")  # one colour per variant
BANDS = {"min–max": (0, 100), "interquartile (25–75 %)": (25, 75)}


def _rgba(color: str, alpha: float) -> str:
    r, g, b = (int(color[i : i + 2], 16) for i in (1, 3, 5))
    return f"rgba({r},{g},{b},{alpha})"


def seed_curves(runs: list[dict]) -> tuple[list[int], np.ndarray]:
    """The evaluation steps and a (seeds, steps) array of greedy returns; NaN where a seed
    has no evaluation at that step (it diverged)."""
    steps = sorted({e["step"] for r in runs for e in r["evals"]})
    grid = np.full((len(runs), len(steps)), np.nan)
    for i, run in enumerate(runs):
        for e in run["evals"]:
            grid[i, steps.index(e["step"])] = e["return_mean"]
    return steps, grid


def compare_returns_chart(variants: list[dict], band: str, per_seed: bool,
                          threshold: float | None) -> go.Figure:  # fmt: skip
    """Each variant's mean greedy return over its seeds against env steps, with the spread
    ``band`` (a key of ``BANDS``) and, if ``per_seed``, every seed's own thin line."""
    traces = []
    low_q, high_q = BANDS[band]
    for variant, color in zip(variants, PALETTE, strict=False):
        steps, grid = seed_curves(variant["runs"])
        if not steps:
            continue
        seen = ~np.isnan(grid).all(axis=0)
        x = [s for s, keep in zip(steps, seen, strict=True) if keep]
        cols = grid[:, seen]
        low, high = np.nanpercentile(cols, low_q, axis=0), np.nanpercentile(cols, high_q, axis=0)
        traces.append(scatter(x + x[::-1], [*high, *low[::-1]], f"{variant['name']} ({band})",
                              fill="toself", line=dict(width=0), fillcolor=_rgba(color, 0.15),
                              hoverinfo="skip", showlegend=False))  # fmt: skip
        if per_seed:
            traces += [scatter(x, row, f"{variant['name']}, seed {run['seed']}",
                               line=dict(color=_rgba(color, 0.45), width=1), showlegend=False)
                       for run, row in zip(variant["runs"], cols, strict=True)]  # fmt: skip
        traces.append(scatter(x, np.nanmean(cols, axis=0), variant["name"], "lines+markers",
                              line=dict(color=color, width=3)))  # fmt: skip
    return figure(
        traces, "Greedy return: mean over seeds, and the spread", AXES["steps"], "return",
        height=380, note=None if traces else "Press Train: curves appear at the first evaluation",
        **(solve_line(threshold) if threshold is not None else {}),
    )  # fmt: skip


def solve_steps_chart(variants: list[dict], steps_run: int) -> go.Figure:
    """Each seed's step to solve, per variant; a seed not solved yet is an open marker at
    the steps run so far."""
    traces = []
    for i, (variant, color) in enumerate(zip(variants, PALETTE, strict=False)):
        runs = variant["runs"]  # each run's marker sits by its place in the variant
        places = i + np.linspace(-0.15, 0.15, max(len(runs), 2))[: len(runs)]
        solved = [(x, r) for x, r in zip(places, runs, strict=True) if r["solved_step"] is not None]
        unsolved = [(x, r) for x, r in zip(places, runs, strict=True) if r["solved_step"] is None]
        traces.append(scatter(
            [x for x, _ in solved], [r["solved_step"] for _, r in solved],
            f"{variant['name']}: solved", "markers", marker=dict(color=color, size=11),
            text=[f"seed {r['seed']}" for _, r in solved], showlegend=False,
        ))  # fmt: skip
        traces.append(scatter(
            [x for x, _ in unsolved], [steps_run] * len(unsolved),
            f"{variant['name']}: not solved", "markers",
            marker=dict(color=color, size=11, symbol="x-open", line=dict(width=2)),
            text=[f"seed {r['seed']}: not solved by step {steps_run:,}" for _, r in unsolved],
            showlegend=False,
        ))  # fmt: skip
    names = [v["name"] for v in variants]
    return figure(
        traces, "Steps to solve, one marker per seed (x: not solved yet)", None,
        AXES["steps"], height=340, showlegend=False,
        xaxis=dict(tickmode="array", tickvals=list(range(len(names))), ticktext=names,
                   range=[-0.5, len(names) - 0.5]),
        yaxis=dict(rangemode="tozero"),
    )  # fmt: skip


def iqm_curve_chart(variants: list[dict], threshold: float | None) -> go.Figure:
    """Each variant's learning curve as the IQM over seeds (``compare.curve_iqm``) with its
    95 % bootstrap interval: how sure the IQM is, not how far the runs spread."""
    traces = []
    for variant, color in zip(variants, PALETTE, strict=False):
        curve = [p for p in variant["curve_iqm"] if p["low"] is not None]
        if not curve:
            continue
        x, low, high = ([p[k] for p in curve] for k in ("step", "low", "high"))
        traces.append(scatter(x + x[::-1], high + low[::-1],
                              f"{variant['name']} (95 % interval)", fill="toself",
                              line=dict(width=0), fillcolor=_rgba(color, 0.2), hoverinfo="skip",
                              showlegend=False))  # fmt: skip
        traces.append(scatter(x, [p["value"] for p in curve], variant["name"], "lines+markers",
                              line=dict(color=color, width=3),
                              text=[f"{p['seeds']} seeds" for p in curve]))  # fmt: skip
    return figure(
        traces, "Greedy return: IQM over seeds, and its 95 % interval", AXES["steps"], "return",
        height=340, note=None if traces else "The IQM needs two seeds' evaluations",
        **(solve_line(threshold) if threshold is not None else {}),
    )  # fmt: skip


def profile_points(returns: list[float]) -> tuple[list[float], list[float]]:
    """The performance profile of ``returns`` as a step curve: for each return x reached,
    the share of runs whose return is x or more (x ascending, shares falling to 1/n)."""
    xs = sorted(returns)
    n = len(xs)
    return xs, [(n - i) / n for i in range(n)]


def performance_profile_chart(variants: list[dict], threshold: float | None) -> go.Figure:
    """Each variant's share of seeds whose last greedy return is at least x, for every x
    (Agarwal et al., 2021's performance profile): a curve to the right is better on more
    runs, with no average in between."""
    traces = []
    for variant, color in zip(variants, PALETTE, strict=False):
        if not variant["final_returns"]:
            continue
        xs, shares = profile_points(variant["final_returns"])
        traces.append(scatter(xs, shares, variant["name"], "lines+markers", line_shape="vh",
                              line=dict(color=color, width=3),
                              marker=dict(color=color, size=8)))  # fmt: skip
    return figure(
        traces, "Performance profile: share of seeds whose last return is at least x", "return",
        "share of seeds", height=340, yaxis=dict(range=[0, 1.05], tickformat=".0%"),
        note=None if traces else "Press Train: the profile appears at the first evaluation",
        **(solve_line(threshold, vertical=True) if threshold is not None else {}),
    )  # fmt: skip
