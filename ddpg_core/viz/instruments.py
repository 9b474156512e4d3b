"""The look-inside views: one update's equations with its numbers, the replay buffer's scatter.

``update_equations(record, i)`` writes, for row i of an ``instruments.update.UpdateRecord``,
each equation of the update with the numbers substituted, as (name, LaTeX) pairs; the page
sets each beside the line of code that computes it. ``buffer_scatter`` draws an
``instruments.replay.BufferView`` over two state axes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import plotly.graph_objects as go

from ddpg_core.viz.figure import COLORBAR_MARGIN, COLORS, figure

DIGITS = 4  # significant digits of every number shown


def num(x: float) -> str:
    """A number for LaTeX, ``DIGITS`` significant digits, braced so a minus reads as a sign."""
    return f"{{{float(x):.{DIGITS}g}}}"


def par(x: float) -> str:
    """``num``, in brackets when negative (after a + or a minus)."""
    return f"({float(x):.{DIGITS}g})" if x < 0 else num(x)


def vector(x: np.ndarray) -> str:
    values = np.atleast_1d(x)
    inner = ",\\ ".join(f"{float(v):.3g}" for v in values)
    return inner if len(values) == 1 else rf"({inner})"


def _first(x: np.ndarray) -> float:
    return float(np.atleast_1d(x)[0])


def transition_latex(rows: dict[str, np.ndarray], i: int, action: str) -> str:
    d = int(rows["terminated"][i])
    return (
        rf"s_i = {vector(rows['obs'][i])},\quad a_i = {action},\quad r_i = {num(rows['reward'][i])}"
        rf",\quad s'_i = {vector(rows['next_obs'][i])},\quad d_i = {d}"
    )


def update_equations(record, i: int, action_value: Callable[[int], float] | None = None):
    """(name, LaTeX) for each equation of row ``i`` of ``record``; ``action_value`` turns a
    DQN action index into its torque."""
    rows, totals = record.rows, record.totals
    if record.kind == "dqn":
        return _dqn_equations(record, rows, totals, i, action_value or float)
    return _actor_critic_equations(record, rows, totals, i)


def _future(record, rows, i: int) -> str:
    if rows["terminated"][i]:
        return r"0 \ \text{(terminated: no future)}"
    return rf"{record.gamma:.4g} \times (1 - 0) \times {par(rows['q_next'][i])}"


def _rows(n: int) -> str:
    return "its one row" if n == 1 else f"all {n} rows"


def _y_latex(record, rows, i: int, bootstrap: str) -> str:
    return (
        rf"\begin{{aligned}} y_i &= r_i + \gamma (1 - d_i)\, {bootstrap} \\"
        rf" &= {num(rows['reward'][i])} + {_future(record, rows, i)}"
        rf" = \mathbf{{{num(rows['y'][i])}}} \end{{aligned}}"
    )


def huber(delta: float) -> float:
    """The Huber loss of one TD error: delta^2 / 2 within [-1, 1], |delta| - 1/2 beyond."""
    return 0.5 * delta**2 if abs(delta) <= 1 else abs(delta) - 0.5


def _critic_lines(record, rows, i: int, loss: str, value: float) -> list[tuple[str, str]]:
    """The TD error and the minibatch's loss (``loss``: its definition, in LaTeX)."""
    q, q_after, delta = rows["q"][i], rows["q_after"][i], float(rows["td"][i])
    row_term = (
        rf"\ell(\delta_i) = {num(huber(delta))}" if record.kind == "dqn"
        else rf"\delta_i^2 = {num(delta**2)}"
    )  # fmt: skip
    return [
        ("td", rf"\delta_i = y_i - Q(s_i, a_i) = {num(rows['y'][i])} - {par(q)}"
               rf" = \mathbf{{{num(delta)}}}"),
        ("loss", rf"\begin{{aligned}} {loss} &= {num(value)}\quad\text{{(over "
                 rf"{_rows(record.size)})}} \\ \text{{this row: }} {row_term}, &\quad"
                 rf" \text{{after the step: }} Q(s_i, a_i) = {num(q_after)} \end{{aligned}}"),
    ]  # fmt: skip


def _actor_critic_equations(record, rows, totals, i: int) -> list[tuple[str, str]]:
    mu_next = vector(rows["mu_next"][i])
    target = "Q'" if record.target_rule != "none" else "Q"
    actor = r"\mu'" if record.target_rule != "none" else r"\mu"
    lines = [
        ("target", rf"{actor}(s'_i) = {mu_next},\quad {target}(s'_i, {actor}(s'_i)) = "
                   rf"{num(rows['q_next'][i])}"),
        ("y", _y_latex(record, rows, i, rf"{target}(s'_i, {actor}(s'_i))")),
        *_critic_lines(record, rows, i, r"L = \tfrac1N \textstyle\sum_j \delta_j^2",
                       totals["critic_loss"]),
        ("actor", rf"\left.\tfrac{{\partial Q}}{{\partial a}}\right|_{{s_i,\,\mu(s_i)}} = "
                  rf"{num(_first(rows['dq_da'][i]))},\quad \mu(s_i): {num(_first(rows['mu'][i]))}"
                  rf" \to {num(_first(rows['mu_after'][i]))}"),
    ]  # fmt: skip
    return [*lines, *_target_lines(record, totals)]


def _dqn_equations(record, rows, totals, i: int, action_value) -> list[tuple[str, str]]:
    target = r"\theta^-" if record.target_rule != "none" else r"\theta"
    a_next = int(rows["a_next"][i])
    greedy, after = int(rows["greedy"][i]), int(rows["greedy_after"][i])
    lines = [
        ("target", rf"\max_{{a'}} Q(s'_i, a' | {target}) = {num(rows['q_next'][i])}\quad"
                   rf"\text{{at }} a' = {action_value(a_next):.3g}"),
        ("y", _y_latex(record, rows, i, rf"\max_{{a'}} Q(s'_i, a' | {target})")),
        *_critic_lines(record, rows, i, r"L(\theta) = \tfrac1N \textstyle\sum_j \ell(\delta_j)",
                       totals["td_loss"]),
        ("greedy", rf"\arg\max_a Q(s_i, a):\ {action_value(greedy):.3g} \to "
                   rf"{action_value(after):.3g}"),
    ]  # fmt: skip
    return [*lines, *_target_lines(record, totals)]


def _target_lines(record, totals) -> list[tuple[str, str]]:
    before, after = totals["target_distance_before"], totals["target_distance_after"]
    if before is None:
        return []
    if record.kind == "dqn":
        moved = r"\text{copied now}" if totals["copied"] else r"\text{no copy this time}"
        rule = r"\theta^- \leftarrow \theta \text{ every } C \text{ env steps}"
        distance = rf"\lVert\theta - \theta^-\rVert = {num(before)} \to {num(after)}"
        return [("targets", rf"\begin{{aligned}} &{rule}: \\ &{distance}\ ({moved})"
                            r" \end{aligned}")]  # fmt: skip
    rule = {
        "soft": r"\theta' \leftarrow \tau\theta + (1 - \tau)\theta'",
        "copy every C": r"\theta' \leftarrow \theta \text{ every } C \text{ updates}",
    }[record.target_rule]
    distance = r"\lVert\theta^\mu - \theta^{\mu'}\rVert + \lVert\theta^Q - \theta^{Q'}\rVert"
    return [("targets", rf"\begin{{aligned}} &{rule}: \\ &{distance} = {num(before)} \to "
                        rf"{num(after)} \end{{aligned}}")]  # fmt: skip


def buffer_scatter(
    x: np.ndarray, y: np.ndarray, colour: np.ndarray, colour_title: str,
    batch: tuple[np.ndarray, np.ndarray], titles: tuple[str, str], title: str,
) -> go.Figure:  # fmt: skip
    """The stored states, coloured by ``colour``, with the latest minibatch ringed in red."""
    stored = dict(
        type="scatter", mode="markers", x=x, y=y, name="stored transitions",
        marker=dict(size=4, color=colour, colorscale="Viridis", showscale=True, opacity=0.7,
                    colorbar=dict(title=dict(text=colour_title, side="right"))),
    )  # fmt: skip
    minibatch = dict(
        type="scatter", mode="markers", x=batch[0], y=batch[1], name="the latest minibatch",
        marker=dict(size=9, color="rgba(0,0,0,0)", line=dict(color=COLORS["eval"], width=1.5)),
    )  # fmt: skip
    return figure([stored, minibatch], title, *titles, height=360, margin=COLORBAR_MARGIN)
