"""Instruments that stop the clock and look inside a run (the lessons' "look inside" views).

- ``update``: one learning step with every number it computed (``traced_update``), taken
  from the agent's own tensors while it runs, for "One update, with its numbers".
- ``replay``: a bounded sample of what the replay buffer holds, with its counts.
- ``timeline``: at most ``timeline.MAX_SNAPSHOTS`` past versions of the agent (weights and
  a greedy episode), thinned evenly, for "Show the agent at step ...".

Nothing here imports Streamlit; the pages draw these with ``ddpg_core.ui.instruments``.
"""
