"""The five things this app needs that Streamlit's public API does not offer, in one place.

Checked on Streamlit ``CHECKED_ON``; ``tests/test_streamlit_private.py`` fails on any other
version, so that an upgrade checks each name here again (then raise ``CHECKED_ON``).

- ``use_app_navigation``: a page opened by its own address (``/ddpg``) before app.py has
  run makes Streamlit fall back to the ``pages/`` directory's automatic navigation, with
  no app.py, so no sidebar of lessons. ``PagesManager.uses_pages_directory`` tells it.
- ``session_id``: the trainer pool counts a learner's runs by browser session
  (``pool.max_runs_per_session``); ``st.context`` has no session id.
- ``session_connected``: whether a session's browser tab is still connected, so that an
  unwatched run is passed over (``ui.worker``); ``st.context`` cannot ask it of another
  thread's session.
- ``browser_url``: the page's address as the browser has it. ``st.context.url`` rebuilds it
  from the page names and, in 1.68, cuts ".../ddpg" to ".../d/ddpg" (it takes the "dpg"
  page's path for the end of "ddpg").
- ``page_hash``: which page this run belongs to (the settings links keep a record per page).
"""

from __future__ import annotations

from collections.abc import Callable
from urllib.parse import urlsplit

from streamlit.runtime import Runtime
from streamlit.runtime.pages_manager import PagesManager
from streamlit.runtime.scriptrunner import get_script_run_ctx

CHECKED_ON = "1.68.0"


def use_app_navigation() -> bool:
    """Turn off the ``pages/`` directory's navigation; whether it was on (then rerun)."""
    if PagesManager.uses_pages_directory:
        PagesManager.uses_pages_directory = False
        return True
    return False


def session_id() -> str | None:
    """This browser session's id (None outside a running script)."""
    ctx = get_script_run_ctx()
    return ctx.session_id if ctx else None


def page_hash() -> str:
    """The running page's script hash ("" outside a running script)."""
    ctx = get_script_run_ctx()
    return ctx.page_script_hash if ctx else ""


def session_connected(session: str) -> Callable[[], bool]:
    """A test of whether ``session``'s tab is still connected (always, without a server)."""
    return lambda: not Runtime.exists() or bool(Runtime.instance().is_active_session(session))


def browser_url() -> str:
    """The page's address in the learner's browser, without its query ("" if unknown)."""
    ctx = get_script_run_ctx()
    info = ctx.context_info if ctx else None
    if info is None or not info.HasField("url"):
        return ""
    return urlsplit(info.url)._replace(query="", fragment="").geturl()
