"""What app.py does around every page: run it inside the navigation, then keep the
server's garbage collection cheap.

**Navigation.**
Streamlit still honours its older multipage mode while no script has called
``st.navigation`` yet: because the lessons live in ``pages/``, a fresh server that is
first opened at a lesson's own address (``/dqn``, a link a teacher shared) runs that
file alone, with a sidebar of file names and none of app.py's page setup. Streamlit
leaves that mode for good as soon as ``st.navigation`` runs once, so a lesson that finds
itself started that way switches the mode off and reruns: the rerun goes through app.py,
which opens the same lesson.

**Garbage collection.** Streamlit can force a full collection after every script and
fragment run (``runner.postScriptGC``); the app turns that off in .streamlit/config.toml,
because with a class of learners those collections took the server's Python lock
(BENCHMARKS.md, "ws_load"). Python's own full collections still walk every long-lived
object: with torch, plotly and gymnasium loaded (and torch._dynamo with sympy, which
torch imports when the first optimiser is built) ~350k of them, 30-100 ms on this
project's 2-core machine. A page's first run is where its imports happen, so after it
``gc.freeze()`` moves everything alive to the permanent generation, which collections
skip. Objects made later (sessions, trainers, charts) are collected as before; those of
the sessions open at a freeze are frozen too, at most once per page and process.
"""

from __future__ import annotations

import gc

import streamlit as st

from ddpg_core.ui.streamlit_private import use_app_navigation


def require_app_navigation() -> None:
    """Call first on every page: rerun through app.py if Streamlit bypassed it."""
    if use_app_navigation():
        st.rerun()


_FROZEN_AFTER: set[str] = set()  # pages whose first run in this process has been frozen


def freeze_after_first_run(page: str) -> None:
    """Call after a page has run: the first time for ``page``, ``gc.freeze()``."""
    if page not in _FROZEN_AFTER:
        _FROZEN_AFTER.add(page)
        gc.freeze()
