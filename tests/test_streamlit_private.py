"""The one module that reaches into Streamlit's private API, against the version it was
checked on: an upgrade fails here until someone checks each name again."""

import streamlit
from streamlit.testing.v1 import AppTest

from ddpg_core.ui import streamlit_private


def test_streamlit_is_the_version_its_private_names_were_checked_on():
    assert streamlit.__version__ == streamlit_private.CHECKED_ON, (
        f"Streamlit {streamlit.__version__}: check each name in ddpg_core/ui/streamlit_private.py "
        f"(checked on {streamlit_private.CHECKED_ON}), then raise CHECKED_ON"
    )


def _script() -> None:
    import streamlit as st

    from ddpg_core.ui import streamlit_private as private

    session = private.session_id()
    st.write(f"session {bool(session)}, page {bool(private.page_hash())}")
    st.write(f"connected {private.session_connected(session)()}, url {private.browser_url()!r}")


def test_outside_a_script_each_says_so_and_inside_each_answers():
    assert streamlit_private.session_id() is None and streamlit_private.page_hash() == ""
    assert streamlit_private.browser_url() == ""
    at = AppTest.from_function(_script).run()
    assert not at.exception
    assert [m.value for m in at.markdown] == ["session True, page True", "connected True, url ''"]
