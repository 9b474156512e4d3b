r"""Pictures of value functions for the value-based lessons (Q-learning, DQN, DPG).

Pure functions of arrays and agents, no Streamlit, in the style of ``ddpg_core.viz``
(whose ``heatmap`` and ``q_slice_chart`` they feed):

- ``q_table_maps`` / ``dqn_value_maps``: max_a Q(s, a) and the greedy torque over
  (angle, angular velocity), from a Q-table or a Q-network, as ``ValueMaps``;
  ``value_map_figures`` draws them.
- ``q_update_latex``: the tabular update with the numbers of the latest one filled in.
- ``table_growth_chart``: how a Q-table grows with the state's dimension.
- ``critic_slice``: Q(s, .) of an actor-critic over the action axis at one state,
  with mu(s) and dQ/da from autograd, for ``viz.q_slice_chart``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go
import torch

from ddpg_core.agents.ddpg import DDPGAgent, evaluating
from ddpg_core.agents.dqn import DQNAgent
from ddpg_core.viz import ANGLE_GRIDS, EVAL_COLOR, heatmap, scatter

AXES = dict(x_title="angle θ (rad, 0 = upright)", y_title="angular velocity θ̇ (rad/s)")
BYTES_PER_ENTRY = 8  # float64, as QLearningAgent stores its table
UNSEEN_COLOR = "#b0b0b0"  # a grey that neither Viridis nor RdBu uses


@dataclass(frozen=True)
class ValueMaps:
    """max_a Q(s, a) and the greedy torque on a grid, both indexed [thetadot, theta].

    Cells that were never updated (tabular only) are NaN: nothing is known there.
    """

    theta: np.ndarray
    thetadot: np.ndarray
    best_q: np.ndarray
    greedy_torque: np.ndarray
    torque_limit: float  # the largest |torque| on offer: the colour scale's ends
    visited: float = 1.0  # fraction of states whose row was ever updated


def q_table_maps(
    q: np.ndarray,
    grid_shape: Sequence[int],
    bin_centers: Sequence[np.ndarray],
    action_values: np.ndarray,
    init_q: float,
) -> ValueMaps:
    """A (n_states, n_actions) table over an (angle, velocity) grid, as two maps.

    ``grid_shape``, ``bin_centers`` come from ``DiscretizeObservation`` (C order, angle
    first); ``action_values`` from ``DiscretizeAction``. A row still equal to ``init_q``
    everywhere was never updated and is left blank.
    """
    n_theta, n_thetadot = grid_shape
    table = q.reshape(n_theta, n_thetadot, q.shape[1]).transpose(1, 0, 2)  # [thetadot, theta, a]
    unseen = np.all(table == init_q, axis=2)
    best = np.where(unseen, np.nan, table.max(axis=2))
    torque = np.where(unseen, np.nan, np.asarray(action_values)[table.argmax(axis=2), 0])
    limit = float(np.abs(action_values).max())
    return ValueMaps(bin_centers[0], bin_centers[1], best, torque, limit, 1 - float(unseen.mean()))


@torch.no_grad()
def dqn_value_maps(agent: DQNAgent, action_values: np.ndarray, n: int = 41) -> ValueMaps:
    """Evaluate a Pendulum Q-network on an n x n grid: it answers for every state."""
    grid = ANGLE_GRIDS["Pendulum-v1"]
    theta = np.linspace(-grid.theta_max, grid.theta_max, n)
    thetadot = np.linspace(-grid.thetadot_max, grid.thetadot_max, n)
    tt, dd = np.meshgrid(theta, thetadot)
    obs = torch.as_tensor(grid.obs(tt.ravel(), dd.ravel()), dtype=torch.float32)
    best, index = agent.q_net(obs).max(dim=1)
    torque = np.asarray(action_values)[index.numpy(), 0].reshape(n, n)
    limit = float(np.abs(action_values).max())
    return ValueMaps(theta, thetadot, best.numpy().reshape(n, n), torque, limit)


def value_map_figures(
    maps: ValueMaps, marker: tuple[float, float] | None = None, marker_name: str = ""
) -> tuple[go.Figure, go.Figure]:
    """Heatmaps of max_a Q and of the greedy torque; ``marker`` (theta, thetadot) on both."""
    overlays = []
    if np.isnan(maps.best_q).any():  # never-visited cells in grey
        overlays.append(dict(
            type="heatmap", x=list(maps.theta), y=list(maps.thetadot),
            z=np.where(np.isnan(maps.best_q), 0.0, np.nan), showscale=False, hoverinfo="skip",
            colorscale=[[0, UNSEEN_COLOR], [1, UNSEEN_COLOR]], name="never visited",
        ))  # fmt: skip
    if marker is not None:
        overlays.append(scatter(
            [marker[0]], [marker[1]], marker_name, "markers",
            marker=dict(symbol="x-thin-open", size=14, color=EVAL_COLOR, line=dict(width=3)),
        ))  # fmt: skip
    nothing_yet = [] if np.isfinite(maps.best_q).any() else [
        dict(text="No state visited yet", showarrow=False, x=0, y=0)
    ]  # fmt: skip
    layout = dict(
        overlays=overlays,
        xaxis={"range": _edges(maps.theta)},  # the cells exactly, even with a marker
        yaxis={"range": _edges(maps.thetadot)},
        annotations=nothing_yet,
        **AXES,
    )
    values = heatmap(
        maps.theta, maps.thetadot, maps.best_q, "max over a of Q(s, a): how good each state is",
        z_title="max Q", colorscale="Viridis", **layout,
    )  # fmt: skip
    limit = maps.torque_limit
    torque = heatmap(
        maps.theta, maps.thetadot, maps.greedy_torque, "Greedy action: argmax over a of Q(s, a)",
        z_title="torque u", zmid=0.0, zrange=(-limit, limit), **layout,
    )  # fmt: skip
    return values, torque


def _edges(centres: np.ndarray) -> list[float]:
    """The outer edges of evenly spaced cells with these centres."""
    half = (centres[1] - centres[0]) / 2
    return [float(centres[0] - half), float(centres[-1] + half)]


# --------------------------------------------------------------------- the update
def _num(x: float) -> str:
    """A number for LaTeX, 3 significant digits, braced so a minus reads as a sign."""
    return f"{{{x:.3g}}}"


def _par(x: float) -> str:
    """``_num``, in brackets when negative (for after a + or a minus)."""
    return f"({x:.3g})" if x < 0 else _num(x)


def _state(theta_thetadot: np.ndarray) -> str:
    theta, thetadot = (float(v) for v in theta_thetadot)
    return rf"(\theta{{=}}{{{theta:.2f}}},\ \dot\theta{{=}}{{{thetadot:.2f}}})"


def q_update_latex(
    update: Mapping[str, float],
    alpha: float,
    gamma: float,
    state: np.ndarray,
    next_state: np.ndarray,
    torque: float,
) -> str:
    """The Q-learning update as an aligned LaTeX block, with the latest numbers in it.

    ``update`` is ``QLearningAgent.last_update``; ``state`` and ``next_state`` are the
    decoded bins (theta, thetadot) of s and s'; ``torque`` is the action a as a torque.
    """
    future = (
        r"0 \ \text{(episode terminated)}"
        if update["terminated"]
        else rf"{gamma:.3g} \times {_par(update['max_next'])}"
    )
    q_old, r, delta = update["q_old"], update["r"], update["td_error"]
    return (
        r"\begin{aligned}"
        rf"s &= {_state(state)}, \quad a = (u{{=}}{{{torque:.2g}}}) \\"
        rf"r &= {_num(r)}, \quad s' = {_state(next_state)} \\[6pt]"
        r"Q(s,a) &\leftarrow Q(s,a) + \alpha\,\big[\,r + \gamma \max_{a'} Q(s',a')"
        r" - Q(s,a)\,\big] \\"
        rf"&= {_num(q_old)} + {alpha:.3g}\,\big[\,{_num(r)} + {future} - {_par(q_old)}\,\big] \\"
        rf"&= {_num(q_old)} + {alpha:.3g} \times {_par(delta)}"
        rf" = \mathbf{{{update['q_new']:.3g}}} \\[6pt]"
        rf"&\text{{target }} y = {_num(update['target'])}, \quad"
        rf" \text{{TD error }} \delta = y - Q(s,a) = {_num(delta)}"
        r"\end{aligned}"
    )


# ------------------------------------------------------------ curse of dimensionality
def table_entries(bins: int, dims: int, n_actions: int) -> int:
    """Entries of a Q-table with ``bins`` per state dimension: bins^dims * n_actions."""
    return bins**dims * n_actions


def table_growth_chart(
    bins: int, n_actions: int, marks: Mapping[int, str], max_dims: int = 12
) -> go.Figure:
    """Q-table entries against the number of state dimensions (log scale), tasks marked."""
    dims = np.arange(1, max_dims + 1)
    entries = [table_entries(bins, int(d), n_actions) for d in dims]
    fig = go.Figure()
    fig.add_scatter(
        x=dims, y=entries, mode="lines+markers", name=f"{bins} bins per dimension",
        hovertemplate="%{x} dims: %{y:.3g} entries<extra></extra>",
    )  # fmt: skip
    for d, name in marks.items():
        fig.add_annotation(x=d, y=np.log10(table_entries(bins, d, n_actions)), text=name)
    gigabyte = 1e9 / BYTES_PER_ENTRY
    fig.add_hline(y=gigabyte, line=dict(color=EVAL_COLOR, dash="dash"))
    fig.add_annotation(  # on a log axis an annotation's y is log10 of the value
        x=1, y=np.log10(gigabyte), text="1 GB of memory", showarrow=False, yshift=10,
        xanchor="left", font_color=EVAL_COLOR,
    )  # fmt: skip
    fig.update_yaxes(type="log", title_text="table entries")
    fig.update_xaxes(title_text="state dimensions", dtick=1)
    fig.update_layout(
        title=f"Size of a Q-table ({bins} bins per dimension, {n_actions} actions)",
        height=320, margin=dict(l=10, r=10, t=50, b=10), showlegend=False,
        uirevision="table_growth",
    )  # fmt: skip
    return fig


# ------------------------------------------------------------------ the DPG slice
@dataclass(frozen=True)
class CriticSlice:
    """Q(s, a) along the action axis at one state, and the actor's point on it."""

    actions: np.ndarray
    q: np.ndarray
    mu: float
    q_mu: float
    dq_da: float


def critic_slice(agent: DDPGAgent, obs: np.ndarray, n: int = 101) -> CriticSlice:
    """Q(s, .) over the (first) action's range, mu(s), and dQ/da at a = mu(s) by autograd.

    dQ/da is the factor the deterministic policy gradient chains into grad_theta mu(s).
    """
    low, high = float(agent.low[0]), float(agent.high[0])
    s = torch.as_tensor(obs, dtype=torch.float32)[None]
    with evaluating(agent.actor, agent.critic):
        with torch.no_grad():
            mu = agent.actor(s)
            grid = torch.linspace(low, high, n)[:, None]
            q = agent.critic(s.expand(n, -1), grid)
        a = mu.clone().requires_grad_(True)
        q_mu = agent.critic(s, a)  # shape (1,)
        (dq_da,) = torch.autograd.grad(q_mu.sum(), a)  # only a's gradient: the weights stay
    return CriticSlice(grid[:, 0].numpy(), q.numpy(), float(mu[0, 0]), q_mu.item(), dq_da.item())
