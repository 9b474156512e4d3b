"""Text that came from outside (a link, a file, a text box) shown on a page as text.

Streamlit renders the text of ``st.error``, ``st.warning``, ``st.caption`` and
``st.markdown`` as Markdown, with its own additions: ``[Sign in](https://…)`` in a
checkpoint's ``env_id`` would be a link, ``![](https://…)`` would load an image, a bare
``https://…`` or ``www.…`` becomes a link, ``:red[…]`` colours, ``$…$`` typesets. So a
string a learner could have chosen goes through one of these before it is shown:

- ``plain(text)``: every ASCII punctuation mark escaped with a backslash (CommonMark lets
  any be escaped), so no construct can start and an address is no longer one; it reads
  as the same characters. Characters that do not print are dropped.
- ``code(text)``: the text as inline code, where nothing is rendered at all.

Both cut the text to ``most`` characters. Nothing here imports Streamlit.
"""

from __future__ import annotations

import string

PUNCTUATION = frozenset(string.punctuation)
SHOWN_CHARS = 200


def cut(text: str, most: int = SHOWN_CHARS) -> str:
    """``text``, cut to ``most`` characters with an ellipsis."""
    return text if len(text) <= most else f"{text[:most]}…"


def plain(text: str, most: int = SHOWN_CHARS) -> str:
    """``text`` with no Markdown, link, colour or math of its own."""
    return "".join(f"\\{c}" if c in PUNCTUATION else c for c in cut(text, most) if c.isprintable())


def code(text: str, most: int = SHOWN_CHARS) -> str:
    """``text`` as inline code (backquotes and characters that do not print become ?)."""
    safe = "".join(c if c.isprintable() and c != "`" else "?" for c in cut(text, most))
    return f"`{safe}`"
