"""Show the library's own source next to the math it implements, read live so it never drifts.

A lesson names the function (or method, or class) that implements an equation, and the
page shows all of it: ``source_excerpt(obj)`` reads its source with its file and line
numbers (``source_line`` one line of it), ``show_source`` prints it, and
``equation_beside_code`` and ``pseudocode_beside_code`` lay math and code side by side.
Functions are shown whole, so what a lesson shows changes only when that function does.
"""

from __future__ import annotations

import inspect
import os
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import streamlit as st

_REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@dataclass(frozen=True)
class Excerpt:
    """The source of one object, with where it lives."""

    text: str
    path: str  # relative to the repository root
    first: int  # 1-based line numbers in that file
    last: int
    name: str  # e.g. "DDPGAgent.critic_target"

    @property
    def where(self) -> str:
        return f"{self.path}, lines {self.first}–{self.last}"


def source_excerpt(obj: Any) -> Excerpt:
    """The whole source of ``obj`` (a decorated function's own, decorators included)."""
    obj = inspect.unwrap(obj)
    lines, first = inspect.getsourcelines(obj)
    path = os.path.relpath(inspect.getsourcefile(obj) or "?", _REPO_ROOT)
    text = textwrap.dedent("".join(lines)).rstrip()
    return Excerpt(text, path, first, first + len(lines) - 1, obj.__qualname__)


def source_line(obj: Any, needle: str) -> tuple[str, str]:
    """The line of ``obj``'s source that contains ``needle``, and where it is ("path, line n")."""
    excerpt = source_excerpt(obj)
    for offset, line in enumerate(excerpt.text.splitlines()):
        if needle in line:
            where = f"`{excerpt.path}`, line {excerpt.first + offset}"
            return line.strip(), f"`{excerpt.name}` · {where}"
    raise ValueError(f"{excerpt.name} has no line with {needle!r}")


def show_source(obj: Any) -> None:
    """st.code of ``obj``'s source, captioned with its name, file and lines."""
    excerpt = source_excerpt(obj)
    st.code(excerpt.text, language="python", wrap_lines=True)
    st.caption(f"`{excerpt.name}` · `{excerpt.where}` (read from the running code)")


def _as_tuple(code: Any) -> tuple:
    return tuple(code) if isinstance(code, tuple | list) else (code,)


def equation_beside_code(latex: str, code: Any, note: str = "") -> None:
    """The equation (and a note under it) on the left; on the right the function that
    implements it, or each of a tuple of functions in turn."""
    left, right = st.columns([1, 1], vertical_alignment="center")
    with left:
        st.latex(latex)
        if note:
            st.caption(note)
    with right:
        for obj in _as_tuple(code):
            show_source(obj)


@dataclass(frozen=True)
class Step:
    """One line of an algorithm's pseudocode (markdown, inline $math$) and the code for it."""

    pseudo: str
    code: Any = None  # a function, a tuple of them, or None (a line with no code of its own)
    indent: int = 0  # nesting depth in the pseudocode


def _codes(step: Step) -> tuple:
    return _as_tuple(step.code) if step.code is not None else ()


def pseudocode_outline(title: str, steps: Sequence[Step]) -> None:
    """The pseudocode alone, a line per step, each naming the functions that implement it."""
    lines = [
        "&emsp;" * step.indent + step.pseudo
        + "".join(f" &ensp;`{inspect.unwrap(obj).__qualname__}`" for obj in _codes(step))
        for step in steps
    ]  # fmt: skip
    st.markdown(f"**{title}**  \n" + "  \n".join(lines))


def pseudocode_beside_code(title: str, steps: Sequence[Step]) -> None:
    """The paper's pseudocode, one row per step, each beside the functions that implement it.

    A function that implements several steps is shown at its first; later rows point to it.
    """
    st.markdown(f"**{title}**")
    shown: set[Any] = set()
    for step in steps:
        left, right = st.columns([2, 3])
        left.markdown("&emsp;" * step.indent + step.pseudo)
        for obj in _codes(step):
            with right:
                if obj in shown:
                    st.caption(f"↑ in `{source_excerpt(obj).name}`, shown above")
                else:
                    show_source(obj)
            shown.add(obj)
