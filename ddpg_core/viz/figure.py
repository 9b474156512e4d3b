"""The one figure helper and the one vocabulary (axis titles, colours, margins) of every chart."""

from __future__ import annotations

import pandas  # noqa: F401 - before any figure: see below
import plotly.graph_objects as go

# Plotly imports pandas lazily, at the first figure it serialises, by looking in sys.modules
# first: when several learners' first charts are drawn at once, one session's thread found
# pandas half imported by another's and failed ("partially initialized module 'pandas' has
# no attribute 'Series'"; bench/hostile.py server, 4 learners opening /ddpg together).
# Importing it here, when the lessons import viz, takes Python's import lock instead.

# The axis titles of the states, actions and values the charts plot, written once.
AXES = {
    "steps": "environment steps",
    "theta": "angle θ (rad, 0 = upright)",
    "thetadot": "angular velocity θ̇ (rad/s)",
    "action": "action a",
    "q": "Q(s, a)",
    "pull": "pull t",
}

COLORS = {
    "episode": "#9aa5b1",  # training episodes, with exploration
    "eval": "#d62728",  # the greedy policy, and what must stand out: mu(s), a marker, regret
    "good": "#2ca02c",  # the solve line, the true values, the way uphill
    "q": "#1f77b4",  # a learned value: the critic's Q, the bandit's estimates
    "mc": "#ff7f0e",  # the return actually collected
    "plan": "#9467bd",  # the planner's path and torque
    "unseen": "#b0b0b0",  # cells never visited: a grey that neither Viridis nor RdBu uses
}

# Fixed margins, wide enough for tick labels such as "-1,500" beside an axis title, and for
# the title with the legend under it. Plotly's automatic margins (its template's default)
# measure every tick label in the browser and then draw the chart a second time: fixed ones
# cut the browser's plotly time by about 40 % (BENCHMARKS.md, "Fixed chart margins").
MARGIN = dict(l=70, r=20, t=80, b=55, autoexpand=False)
COLORBAR_MARGIN = MARGIN | dict(r=100)
AXIS = dict(automargin=False, ticklabeloverflow="allow")  # every axis of a fixed-margin chart
# Small automatic margins (plotly widens them to fit): the lessons' one-off charts, scenes.
COMPACT_MARGIN = dict(l=10, r=10, t=50, b=10)
SCENE_MARGIN = dict(l=10, r=10, t=40, b=10)
LEGEND = dict(orientation="h", yanchor="bottom", y=1.0, x=0)


def figure(
    data: list[dict] | go.Figure, title: str, x_title: str | None = None,
    y_title: str | None = None, *, height: int = 320, margin: dict = MARGIN,
    note: str | None = None, **layout,
) -> go.Figure:  # fmt: skip
    """A titled figure from plain trace dicts (with their ``type``) and layout, in one call.

    Plotly validates and copies whatever it is given at every ``add_*`` or ``update_*``
    call; handing it everything at once is about ten times faster, and the live pages
    draw ten figures per refresh. ``data`` may instead be a figure that already holds its
    traces (a ``make_subplots`` grid): it gets the same layout. ``x_title``/``y_title`` join any
    ``xaxis``/``yaxis`` entries; ``note`` is a centred text for an empty chart; the rest
    goes to the layout. The legend sits under the title unless ``showlegend=False``. With
    fixed margins (``MARGIN``) every axis named in the layout gets ``AXIS``.
    """
    layout = {
        "title": {"text": title}, "height": height, "margin": margin, "uirevision": title,
        **({"legend": LEGEND} if layout.get("showlegend", True) else {}),
    } | layout  # fmt: skip
    for name, text in (("xaxis", x_title), ("yaxis", y_title)):
        if text is not None:
            layout[name] = {"title": {"text": text}} | layout.get(name, {})
    if note:
        layout["annotations"] = [*layout.get("annotations", ()), _centred(note)]
    if margin.get("autoexpand") is False:
        for name in [name for name in layout if name.startswith(("xaxis", "yaxis"))]:
            layout[name] = AXIS | layout[name]
    if isinstance(data, go.Figure):
        return data.update_layout(layout)
    return go.Figure(data=data, layout=layout)


def _centred(text: str) -> dict:
    """A note for an empty figure, centred across it and above its middle, where an empty
    returns chart draws its solve line."""
    return dict(text=text, showarrow=False, xref="paper", yref="paper", x=0.5, y=0.75)


def scatter(x, y, name: str, mode: str = "lines", **style) -> dict:
    """A scatter trace as a plain dict, for ``figure`` and ``heatmap``'s overlays."""
    return dict(type="scatter", x=list(x), y=list(y), name=name, mode=mode, **style)
