"""Plotly figure builders: pure functions from data (a History, arrays) to ``go.Figure``.

Nothing here imports Streamlit, calls an agent or evaluates a network: what the networks
say over a grid of states comes from ``ddpg_core.labs.probe`` as arrays, and is drawn here.
Figures set ``uirevision`` so that a learner's zoom survives the app redrawing them.

- ``figure``: the one figure helper, and the vocabulary every chart uses (``AXES``,
  ``COLORS``, margins).
- ``training``: returns, the critic against Monte Carlo, losses, target distance, noise,
  any logged metric.
- ``maps``: heatmaps over (angle, angular velocity) of an actor-critic, a Q-table or a
  Q-network, and Q(s, .) over the actions of one state.
- ``scenes``: an environment drawn from its physical state, as a figure, a recorded
  episode's animation, or a looping GIF.
- ``compare``: the Compare lesson's returns over seeds with their spread, their IQM with its
  interval, the performance profile, steps to solve.
- ``instruments``: one update's equations with its numbers, the replay buffer's scatter.
- ``gridworld``: lesson 3's values on a gridworld with the greedy arrows, the Bellman
  residual per sweep.
- ``policy_gradient``: lesson 7's softmax policy on the grid (arrows sized by probability),
  REINFORCE's returns, the spread of its gradient estimates with and without a baseline.
- ``control``: lesson 5's gridworld: a learner's Q on the grid with its last episode's
  path, and the sum of rewards per episode of SARSA beside Q-learning.
- ``lessons``: what only one lesson draws (the bandit, the pendulum run and its plan, the
  Q-learning update, the size of a Q-table).

The public builders are importable from here: ``from ddpg_core import viz``, then
``viz.returns_chart(history)``.
"""

from ddpg_core.viz.compare import (
    BANDS,
    compare_returns_chart,
    iqm_curve_chart,
    performance_profile_chart,
    solve_steps_chart,
)
from ddpg_core.viz.control import cliff_returns_chart, q_grid
from ddpg_core.viz.gridworld import residual_chart, value_grid
from ddpg_core.viz.instruments import buffer_scatter
from ddpg_core.viz.lessons import (
    bandit_curves_chart,
    bandit_estimates_chart,
    epsilon_comparison_chart,
    pendulum_trace_chart,
    q_update_latex,
    table_entries,
    table_growth_chart,
    with_planned_path,
    with_torque,
)
from ddpg_core.viz.maps import (
    actor_critic_map_figures,
    heatmap,
    q_slice_chart,
    value_map_figures,
)
from ddpg_core.viz.policy_gradient import (
    learner_returns_chart,
    policy_grid,
    runs_returns_chart,
    spread_histogram,
)
from ddpg_core.viz.scenes import SCENES, episode_animation, episode_gif, scene_figure
from ddpg_core.viz.training import (
    losses_chart,
    metric_chart,
    noise_chart,
    q_vs_mc_chart,
    returns_chart,
    target_distance_chart,
)

__all__ = [
    "BANDS",
    "SCENES",
    "actor_critic_map_figures",
    "bandit_curves_chart",
    "bandit_estimates_chart",
    "buffer_scatter",
    "cliff_returns_chart",
    "compare_returns_chart",
    "episode_animation",
    "episode_gif",
    "epsilon_comparison_chart",
    "heatmap",
    "iqm_curve_chart",
    "learner_returns_chart",
    "losses_chart",
    "metric_chart",
    "noise_chart",
    "pendulum_trace_chart",
    "performance_profile_chart",
    "policy_grid",
    "q_grid",
    "q_slice_chart",
    "q_update_latex",
    "q_vs_mc_chart",
    "residual_chart",
    "returns_chart",
    "runs_returns_chart",
    "scene_figure",
    "solve_steps_chart",
    "spread_histogram",
    "table_entries",
    "table_growth_chart",
    "target_distance_chart",
    "value_grid",
    "value_map_figures",
    "with_planned_path",
    "with_torque",
]
