"""Text that came from outside (a link, a file, a text box) shown on a page as text.

Streamlit renders the text of ``st.error``, ``st.warning``, ``st.caption`` and
``st.markdown`` as Markdown, with its own additions: ``[Sign in](https://…)`` in a
checkpoint's ``env_id`` would be a link, ``![](https://…)`` would load an image, a bare
``https://…`` or ``www.…`` becomes a link, ``:red[…]`` colours, ``$…$`` typesets. So a
string a learner could have chosen goes through one of these before it is shown:

- ``plain(text)``: every ASCII punctuation mark escaped with a backslash (CommonMark lets
  any be escaped), so no construct can start; and an invisible WORD JOINER (U+2060) after
  each ``:``, before each ``@`` and inside each ``www``, since Streamlit turns addresses
  and e-mail addresses in plain text into links whatever their escapes. It reads as the
  same characters. Characters that do not print are dropped.
- ``code(text)``: the text as inline code, where nothing is rendered at all.

Both cut the text to ``most`` characters. Nothing here imports Streamlit.
"""

from __future__ import annotations

import re
import string

from ddpg_core.config import shorten

PUNCTUATION = frozenset(string.punctuation)
SHOWN_CHARS = 200
JOINER = "\u2060"  # WORD JOINER: shows nothing, and no address runs across it
WWW = re.compile("(ww)(w)", re.IGNORECASE)


def plain(text: str, most: int = SHOWN_CHARS) -> str:
    """``text`` with no Markdown, link, colour or math of its own."""
    escaped = "".join(
        f"\\{c}" if c in PUNCTUATION else c for c in shorten(text, most) if c.isprintable()
    )
    unlinked = escaped.replace("\\:", f"\\:{JOINER}").replace("\\@", f"{JOINER}\\@")
    return WWW.sub(f"\\1{JOINER}\\2", unlinked)


def code(text: str, most: int = SHOWN_CHARS) -> str:
    """``text`` as inline code (backquotes and characters that do not print become ?)."""
    safe = "".join(c if c.isprintable() and c != "`" else "?" for c in shorten(text, most))
    return f"`{safe}`"
