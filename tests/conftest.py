"""What every test process shares: torch on one intra-op thread, as app.py sets it for the app
(importing ddpg_core never does; AppTest runs pages without app.py), and the trainer pool's
caps lifted: AppTest gives every session the same id ("test session id"), so the pool would
count the runs of every test in this process as one learner's. tests/test_hostile.py checks
the caps themselves."""

import os

from ddpg_core.nets import set_torch_threads

set_torch_threads(1)
os.environ.setdefault("DDPG_LAB_MAX_RUNS_PER_SESSION", "100000")
os.environ.setdefault("DDPG_LAB_MAX_RUNS", "100000")
