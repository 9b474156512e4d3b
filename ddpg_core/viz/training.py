"""Training curves from a run's ``History``: returns, the critic against Monte Carlo, losses,
the target networks' distance, the exploration noise, and any logged metric."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

import numpy as np
import plotly.graph_objects as go

from ddpg_core.viz.figure import AXES, COLORS, figure, scatter

if TYPE_CHECKING:
    from ddpg_core.trainer import History


def solve_line(threshold: float, vertical: bool = False) -> dict:
    """Layout entries for a dashed line at the solve threshold, labelled: across the chart
    where its y axis is a return, or up it (``vertical``) where its x axis is."""
    at, across = ("x", "y") if vertical else ("y", "x")  # the threshold's axis, the other
    return dict(
        shapes=[{"type": "line", f"{across}ref": "paper", f"{across}0": 0, f"{across}1": 1,
                 f"{at}0": threshold, f"{at}1": threshold,
                 "line": dict(color=COLORS["good"], dash="dash")}],
        annotations=[{"text": f"solved ({threshold:g})", f"{across}ref": "paper", across: 1,
                      at: threshold, "xanchor": "left" if vertical else "right",
                      "yanchor": "top" if vertical else "bottom", "showarrow": False}],
    )  # fmt: skip


def returns_chart(history: History, threshold: float | None = None) -> go.Figure:
    """Episode returns (with exploration noise), greedy eval mean +- std, and the solve line."""
    eps, evals = history.episodes, history.evals
    traces = [
        scatter([e["step"] for e in eps], [e["return"] for e in eps],
                 "training episode (with noise)", "markers",
                 marker=dict(color=COLORS["episode"], size=5)),
    ]  # fmt: skip
    if evals:
        steps = [e["step"] for e in evals]
        mean = np.array([e["return_mean"] for e in evals])
        std = np.array([e["return_std"] for e in evals])
        traces += [
            scatter(steps + steps[::-1], [*(mean + std), *(mean - std)[::-1]], "eval ± std",
                     fill="toself", line=dict(width=0), fillcolor="rgba(214,39,40,0.15)",
                     hoverinfo="skip", showlegend=False),
            scatter(steps, mean, "greedy eval (mean)", "lines+markers",
                     line=dict(color=COLORS["eval"])),
        ]  # fmt: skip
    return figure(
        traces, "Return per episode", AXES["steps"], "return",
        note=None if eps or evals else "Press Train: returns appear as episodes finish",
        **(solve_line(threshold) if threshold is not None else {}),
    )  # fmt: skip


def q_vs_mc_chart(history: History, learner: str = "Critic") -> go.Figure:
    """The learner's predicted Q(s_t, a_t) beside the discounted return actually obtained
    (``learner``: whose estimate, for the title: the critic, or DQN's Q-network)."""
    evals = [e for e in history.evals if e.get("q_pred") is not None]
    steps = [e["step"] for e in evals]
    traces = [
        scatter(steps, [e["q_pred"] for e in evals], "predicted Q(s, a)", "lines+markers",
                 line=dict(color=COLORS["q"])),
        scatter(steps, [e["mc_return"] for e in evals], "actual discounted return",
                 "lines+markers", line=dict(color=COLORS["mc"], dash="dot")),
    ]  # fmt: skip
    return figure(
        traces, f"{learner}'s estimate vs Monte Carlo return", AXES["steps"], "value",
        note=None if evals else "Filled in at every evaluation",
    )  # fmt: skip


def metric_chart(
    history: History, keys: Mapping[str, str], title: str, y_title: str, log_y: bool = False
) -> go.Figure:
    """Lines for the logged metrics ``keys`` (metric name -> legend label) against step."""
    steps = history.metrics.get("step", [])
    traces = []
    for key, label in keys.items():
        values = history.metrics.get(key, [])
        pts = [(s, v) for s, v in zip(steps, values, strict=False) if v is not None]
        traces.append(scatter([s for s, _ in pts], [v for _, v in pts], label))
    return figure(
        traces, title, AXES["steps"], y_title,
        note=None if steps else "Logged as learning runs",
        yaxis={"type": "log"} if log_y else {},
    )  # fmt: skip


def losses_chart(history: History) -> go.Figure:
    """Critic loss (log scale) above actor loss, -mean Q(s, mu(s)), sharing the step axis."""
    steps = history.metrics.get("step", [])
    critic = history.metrics.get("critic_loss", [])
    actor = history.metrics.get("actor_loss", [])
    traces = [
        scatter(steps[: len(critic)], critic, "critic loss L", yaxis="y"),
        scatter(steps[: len(actor)], actor, "actor loss -Q(s, μ(s))", yaxis="y2"),
    ]
    return figure(
        traces, "Losses", AXES["steps"], "critic (log)", height=380,
        note=None if steps else "Logged as learning runs",
        xaxis={"anchor": "y2"},  # one step axis, under the lower panel
        yaxis={"type": "log", "dtick": 1, "domain": [0.54, 1.0]},
        yaxis2={"title": {"text": "actor"}, "domain": [0.0, 0.46], "anchor": "x"},
    )  # fmt: skip


def target_distance_chart(history: History) -> go.Figure:
    """||θ - θ'||: how far the target networks trail the online ones."""
    return metric_chart(
        history, {"target_dist": "‖θ − θ′‖ (actor + critic)"},
        "Distance to the target networks", "parameter distance",
    )  # fmt: skip


def noise_chart(points: Iterable[tuple[int, float]]) -> go.Figure:
    """The exploration noise added to the first action dimension, step by step (a
    ``callbacks.NoiseTrace``'s points)."""
    pts = list(points)
    trace = scatter([s for s, _ in pts], [v for _, v in pts], "noise N_t", line=dict(width=1))
    return figure(
        [trace], "Exploration noise (latest steps)", AXES["steps"],
        "N_t (× half the action range)",
        note=None if pts else "Noise is added once learning starts",
    )  # fmt: skip
