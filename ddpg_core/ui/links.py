"""A page's settings in its URL, so that a link reproduces the run.

Every setting widget of a lesson is *linked*: declared, just before the widget is created,
with the name it has in the URL (a config field's name, ``tau``; a page's own setting by a
short name, ``env``), its widget key, its default and how to read it from text.
``knob_widget`` and ``seed_input`` link themselves; a page links its own widgets::

    link_choice("env", "ddpg.env", list(ENVS))
    env_id = st.selectbox("Environment", list(ENVS), format_func=ENVS.get, key="ddpg.env")
    ...  # more linked widgets
    settings_link()  # after the page's last linked widget

On the session's first run of a page, each linked widget starts from the URL's value (its
widget key set in ``st.session_state`` before the widget exists). A value that cannot be
used, and a name the page does not know, are listed in one notice at the top of the
sidebar; those widgets keep their defaults, all the others still take the link's values.
``settings_link`` then writes the widgets' values to the URL (when one changed) and puts
"Copy a link to these settings" in the sidebar. Widgets the page does not show in a run
(θ_OU with Gaussian noise) leave the URL.

Streamlit forgets the value of every widget a run does not draw, so a learner who opened
another lesson would come back to the defaults. ``keep_settings``, which the entry point
calls before each page, saves every linked widget's value again (and any other widget
``keep`` names): the lesson's settings are as the learner left them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlencode

import streamlit as st
from streamlit.delta_generator import DeltaGenerator

from ddpg_core.config import shorten
from ddpg_core.ui.markup import code, plain
from ddpg_core.ui.streamlit_private import browser_url, page_hash

SHOWN_CHARS = 40  # a value longer than this is cut in the notice


@dataclass(frozen=True)
class Linked:
    """One widget's setting in the URL: ``name=text(value)``; ``parse`` reads the text back
    and raises ValueError, saying why, when it is no value of the widget."""

    name: str
    key: str
    default: Any
    parse: Callable[[str], Any]
    text: Callable[[Any], str]


@dataclass
class _Run:
    """What one script run of a page has linked so far."""

    page: str
    first: bool  # the session's first run of this page: widgets start from the URL
    linked: dict[str, Linked] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    notice: DeltaGenerator | None = None


def to_text(value: Any) -> str:
    """A value as the URL writes it: true/false, 0.005 (exactly, as repr), 64-64, Pendulum-v1."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple):
        return "-".join(map(to_text, value))
    return str(value)


_KEPT = "links.kept"  # session state: the widget keys that keep_settings saves again


def keep(key: str) -> None:
    """Keep this widget's value while its page is not shown (linked widgets keep theirs)."""
    st.session_state.setdefault(_KEPT, set()).add(key)


def keep_settings() -> None:
    """Before a page runs: save again the value of each kept widget, so that Streamlit,
    which drops the state of widgets a run does not draw, keeps it for the learner's return
    (Streamlit's documented way to keep widget values across the pages of an app). Its
    widgets' own ``persist_state="session"`` (1.68) would do the same, given at each of the
    lessons' 30-odd setting widgets; here declaring a setting (``link``) is what keeps it."""
    state = st.session_state
    for key in state.get(_KEPT, ()):
        if key in state:
            state[key] = state[key]


def link(setting: Linked) -> None:
    """Declare a widget's URL setting; call just before the widget is created."""
    run = _run()
    run.linked[setting.name] = setting
    keep(setting.key)
    seeded: set[str] = st.session_state.setdefault("links.seeded", set())
    raw = st.query_params.get(setting.name)
    if not run.first or raw is None or setting.key in seeded:
        return
    seeded.add(setting.key)  # once per session: a later run keeps what the learner chose
    try:
        st.session_state[setting.key] = setting.parse(raw)
    except ValueError as err:
        used = setting.text(setting.default)
        why = plain(str(err))
        run.problems.append(f"{_shown(setting.name, raw)}: {why}; used {code(used)} instead")


def link_choice(
    name: str,
    key: str,
    options: Sequence[Any],
    default: Any = None,
    text: Callable[[Any], str] = to_text,
) -> None:
    """Link a widget over ``options`` (selectbox, radio, select slider, toggle): the URL
    holds ``text(option)``; a number matches its option however it is written (5e-3)."""
    default = options[0] if default is None else default
    link(Linked(name, key, default, _choice(options, text), text))


def link_number(name: str, key: str, low: float, high: float, default: float) -> None:
    """Link a slider or number input from ``low`` to ``high`` (whole numbers if all are ints)."""
    whole = all(isinstance(v, int) for v in (low, high, default))

    def parse(raw: str) -> float:
        value = _number(raw)
        if value is None:
            raise ValueError("not a finite number")
        if not low <= value <= high:
            raise ValueError(f"outside {to_text(low)} to {to_text(high)}")
        if whole and not value.is_integer():
            raise ValueError("not a whole number")
        return int(value) if whole else value

    link(Linked(name, key, default, parse, to_text))


def link_options(
    name: str, key: str, options: Sequence[str], default: Sequence[str], most: int
) -> None:
    """Link a multiselect of at most ``most`` of ``options``: the URL holds ``a,b,c``."""

    def parse(raw: str) -> list[str]:
        chosen = list(dict.fromkeys(n.strip() for n in raw.split(",") if n.strip()))
        wrong = [n for n in chosen if n not in options]
        if wrong:
            raise ValueError(f"{shorten(wrong[0], SHOWN_CHARS)} is not one of the choices")
        if len(chosen) > most:
            raise ValueError(f"more than {most}")
        return chosen

    link(Linked(name, key, list(default), parse, ",".join))


def link_text(name: str, key: str, check: Callable[[str], Any], most: int = 200) -> None:
    """Link a text input (default empty): ``check(text)`` raises ValueError if it is unusable."""

    def parse(raw: str) -> str:
        if len(raw) > most:
            raise ValueError(f"longer than {most} characters")
        if raw.strip():
            check(raw)
        return raw

    link(Linked(name, key, "", parse, str))


def _choice(options: Sequence[Any], text: Callable[[Any], str]) -> Callable[[str], Any]:
    """The parse of ``link_choice``: the option whose text is ``raw`` (or equals it as a number)."""

    def parse(raw: str) -> Any:
        for option in options:
            if _same(raw, text(option)):
                return option
        raise ValueError("not one of the choices")

    return parse


def settings_link() -> None:
    """After a page's last linked widget: the notice of what a link could not set, the
    widgets' values in the URL, and "Copy a link to these settings" in the sidebar."""
    run: _Run | None = st.session_state.pop("links.run", None)
    if run is None:
        return
    st.session_state.setdefault("links.pages", set()).add(run.page)
    state = st.session_state
    values = {n: s.text(state[s.key]) for n, s in run.linked.items() if s.key in state}
    if run.first:
        given = st.query_params.to_dict()
        unknown = [_shown(n, v) for n, v in given.items() if n not in run.linked]
        run.problems += [f"{shown}: no such setting here, ignored" for shown in unknown]
    if run.problems and run.notice is not None:
        run.notice.warning(_notice(run.problems), icon=":material/link_off:")
    if st.query_params.to_dict() != values:
        st.query_params.from_dict(values)
    _copy_control(values)


def _copy_control(values: dict[str, str]) -> None:
    with st.sidebar.popover("Copy a link to these settings", icon=":material/link:"):
        st.code(f"{browser_url()}?{urlencode(values)}", language=None, wrap_lines=True)
        st.caption(
            "Opening this link sets every setting of this page as it is now: with the same "
            "seed, as many steps train the same run."
        )


def _run() -> _Run:
    """This run's record, begun by the run's first linked widget."""
    page = page_hash()
    run: _Run | None = st.session_state.get("links.run")
    if run is None or run.page != page:
        first = page not in st.session_state.get("links.pages", set())
        run = st.session_state["links.run"] = _Run(page, first)
        if first and st.query_params:
            run.notice = st.sidebar.empty()  # at the top of the page's sidebar
    return run


def _notice(problems: list[str]) -> str:
    lines = "\n".join(f"- {p}" for p in problems)
    return (
        "**Some settings in this link could not be used.** They keep their defaults; the "
        f"rest come from the link.\n{lines}"
    )


def _shown(name: str, raw: str) -> str:
    return code(f"{shorten(name, SHOWN_CHARS)}={shorten(raw, SHOWN_CHARS)}")


def _same(raw: str, text: str) -> bool:
    if raw.strip().lower() == text.lower():
        return True
    a, b = _number(raw), _number(text)
    return a is not None and b is not None and math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None
