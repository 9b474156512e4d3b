"""Serving live runs to the class: the trainer pool and what a page talks to it with.

- ``pool``: worker processes that train jobs (one per core, fair turns, caps, a watchdog;
  the ``Job`` protocol), ``RemoteRun`` (the one client of a job: ``start``, ``pause``,
  ``sync``, ``apply``) and ``follow`` (the one wait for jobs to end);
- ``snapshot``: a live Trainer as a job (``TrainerJob``), its progress as deltas, and
  ``TrainerView``, the page's view that draws them;
- ``live_run``: ``LiveRun``, the page's side of one live job (its view, its buttons' calls);
- ``limits``: what one learner may ask of a class server (the cost of a job's step).

Nothing here imports Streamlit (``ddpg_core.ui`` draws).
"""
