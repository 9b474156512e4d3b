"""Plotly figure builders: pure functions from data (a History, arrays) to ``go.Figure``.

Nothing here imports Streamlit, so every figure can be built and checked headless.
Figures set ``uirevision`` so that a learner's zoom survives the app redrawing them.

- Training curves: ``returns_chart``, ``q_vs_mc_chart``, ``losses_chart``,
  ``target_distance_chart``, ``noise_chart``, ``metric_chart`` (any logged metric).
- Value pictures: ``heatmap`` (any 2-D grid), ``angle_grid`` (evaluate an actor-critic
  over angle x angular velocity), ``q_slice_chart`` (Q(s, .) with mu(s) and dQ/da).
- Scenes: ``scene_figure`` (one physical state) and ``episode_animation`` (a recorded
  episode, with Play and a time slider) for the pendulum, the pymunk cart-poles and
  MuJoCo's InvertedPendulum; ``episode_gif`` draws the same scene into a looping GIF that
  plays by itself (for a panel that refreshes while training runs).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go

from ddpg_core.envs import BALANCE_ID, SWINGUP_ID
from ddpg_core.trainer import History

EPISODE_COLOR, EVAL_COLOR, THRESHOLD_COLOR = "#9aa5b1", "#d62728", "#2ca02c"
Q_COLOR, MC_COLOR = "#1f77b4", "#ff7f0e"


# Fixed margins, wide enough for tick labels such as "-1,500" beside an axis title, and for
# the title with the legend under it. Plotly's automatic margins (its template's default)
# measure every tick label in the browser and then draw the chart a second time: fixed ones
# cut the browser's plotly time by about 40 % (BENCHMARKS.md, "Fixed chart margins").
MARGIN = dict(l=70, r=20, t=80, b=55, autoexpand=False)
COLORBAR_MARGIN = MARGIN | dict(r=100)
AXIS = dict(automargin=False, ticklabeloverflow="allow")
LEGEND = dict(orientation="h", yanchor="bottom", y=1.0, x=0)


def _figure(
    traces: list[dict], title: str, x_title: str, y_title: str, *, height: int = 320,
    note: str | None = None, **layout,
) -> go.Figure:  # fmt: skip
    """A figure made in one call from plain dicts: traces (with their ``type``) and layout.

    Plotly validates and copies whatever it is given at every ``add_*`` or ``update_*``
    call; handing it everything at once is about ten times faster, and the live pages
    draw ten figures per refresh. ``note`` is a centred text for an empty chart;
    ``xaxis``/``yaxis`` entries are merged into the titled axes; the rest goes to layout.
    Every axis (``yaxis2`` too) gets ``AXIS``: no automatic margins.
    """
    base = {
        "title": {"text": title}, "height": height, "margin": MARGIN, "legend": LEGEND,
        "uirevision": title,
        "xaxis": {"title": {"text": x_title}} | layout.pop("xaxis", {}),
        "yaxis": {"title": {"text": y_title}} | layout.pop("yaxis", {}),
    }  # fmt: skip
    if note:
        layout["annotations"] = [*layout.get("annotations", ()), _centred(note)]
    merged = base | layout
    for name in [name for name in merged if name.startswith(("xaxis", "yaxis"))]:
        merged[name] = AXIS | merged[name]
    return go.Figure(data=traces, layout=merged)


def _centred(text: str) -> dict:
    """A note for an empty figure, centred across it and above its middle, where an empty
    returns chart draws its solve line."""
    return dict(text=text, showarrow=False, xref="paper", yref="paper", x=0.5, y=0.75)


def scatter(x, y, name: str, mode: str = "lines", **style) -> dict:
    """A scatter trace as a plain dict, for ``heatmap``'s overlays and the builders here."""
    return dict(type="scatter", x=list(x), y=list(y), name=name, mode=mode, **style)


def solve_line(threshold: float) -> dict:
    """Layout entries for a dashed horizontal line at the solve threshold, labelled."""
    return dict(
        shapes=[dict(type="line", xref="paper", x0=0, x1=1, y0=threshold, y1=threshold,
                     line=dict(color=THRESHOLD_COLOR, dash="dash"))],
        annotations=[dict(text=f"solved ({threshold:g})", xref="paper", x=1, y=threshold,
                          xanchor="right", yanchor="bottom", showarrow=False)],
    )  # fmt: skip


# ------------------------------------------------------------------ training curves
def returns_chart(history: History, threshold: float | None = None) -> go.Figure:
    """Episode returns (with exploration noise), greedy eval mean +- std, and the solve line."""
    eps, evals = history.episodes, history.evals
    traces = [
        scatter([e["step"] for e in eps], [e["return"] for e in eps],
                 "training episode (with noise)", "markers",
                 marker=dict(color=EPISODE_COLOR, size=5)),
    ]  # fmt: skip
    if evals:
        steps = [e["step"] for e in evals]
        mean = np.array([e["return_mean"] for e in evals])
        std = np.array([e["return_std"] for e in evals])
        traces += [
            scatter(steps + steps[::-1], [*(mean + std), *(mean - std)[::-1]], "eval ± std",
                     fill="toself", line=dict(width=0), fillcolor="rgba(214,39,40,0.15)",
                     hoverinfo="skip", showlegend=False),
            scatter(steps, mean, "greedy eval (mean)", "lines+markers",
                     line=dict(color=EVAL_COLOR)),
        ]  # fmt: skip
    return _figure(
        traces, "Return per episode", "environment steps", "return",
        note=None if eps or evals else "Press Train: returns appear as episodes finish",
        **(solve_line(threshold) if threshold is not None else {}),
    )  # fmt: skip


def q_vs_mc_chart(history: History) -> go.Figure:
    """The critic's predicted Q(s_t, a_t) beside the discounted return actually obtained."""
    evals = [e for e in history.evals if e.get("q_pred") is not None]
    steps = [e["step"] for e in evals]
    traces = [
        scatter(steps, [e["q_pred"] for e in evals], "predicted Q(s, a)", "lines+markers",
                 line=dict(color=Q_COLOR)),
        scatter(steps, [e["mc_return"] for e in evals], "actual discounted return",
                 "lines+markers", line=dict(color=MC_COLOR, dash="dot")),
    ]  # fmt: skip
    return _figure(
        traces, "Critic's estimate vs Monte Carlo return", "environment steps", "value",
        note=None if evals else "Filled in at every evaluation",
    )  # fmt: skip


def metric_chart(
    history: History, keys: Mapping[str, str], title: str, y_title: str, log_y: bool = False
) -> go.Figure:
    """Lines for the logged metrics ``keys`` (metric name -> legend label) against step."""
    steps = history.metrics.get("step", [])
    traces = []
    for key, label in keys.items():
        values = history.metrics.get(key, [])
        pts = [(s, v) for s, v in zip(steps, values, strict=False) if v is not None]
        traces.append(scatter([s for s, _ in pts], [v for _, v in pts], label))
    return _figure(
        traces, title, "environment steps", y_title,
        note=None if steps else "Logged as learning runs",
        yaxis={"type": "log"} if log_y else {},
    )  # fmt: skip


def losses_chart(history: History) -> go.Figure:
    """Critic loss (log scale) above actor loss, -mean Q(s, mu(s)), sharing the step axis."""
    steps = history.metrics.get("step", [])
    critic = history.metrics.get("critic_loss", [])
    actor = history.metrics.get("actor_loss", [])
    traces = [
        scatter(steps[: len(critic)], critic, "critic loss L", yaxis="y"),
        scatter(steps[: len(actor)], actor, "actor loss -Q(s, μ(s))", yaxis="y2"),
    ]
    return _figure(
        traces, "Losses", "environment steps", "critic (log)", height=380,
        note=None if steps else "Logged as learning runs",
        xaxis={"anchor": "y2"},  # one step axis, under the lower panel
        yaxis={"type": "log", "dtick": 1, "domain": [0.54, 1.0]},
        yaxis2={"title": {"text": "actor"}, "domain": [0.0, 0.46], "anchor": "x"},
    )  # fmt: skip


def target_distance_chart(history: History) -> go.Figure:
    """||θ - θ'||: how far the target networks trail the online ones."""
    return metric_chart(
        history, {"target_dist": "‖θ − θ′‖ (actor + critic)"},
        "Distance to the target networks", "parameter distance",
    )  # fmt: skip


def noise_chart(history: History) -> go.Figure:
    """The exploration noise added to the first action dimension, step by step."""
    pts = list(history.noise)
    trace = scatter([s for s, _ in pts], [v for _, v in pts], "noise N_t", line=dict(width=1))
    return _figure(
        [trace], "Exploration noise (latest steps)", "environment steps",
        "N_t (× half the action range)",
        note=None if pts else "Noise is added once learning starts",
    )  # fmt: skip


# ------------------------------------------------------------------ value pictures
def heatmap(
    x: Sequence[float],
    y: Sequence[float],
    z: np.ndarray,
    title: str,
    x_title: str,
    y_title: str,
    z_title: str = "",
    colorscale: str = "RdBu",
    zmid: float | None = None,
    *,
    zrange: tuple[float, float] | None = None,
    overlays: Sequence[dict] = (),
    **layout,
) -> go.Figure:
    """A heatmap of ``z[i, j]`` at (x[j], y[i]); x and y are cell centres.

    ``zrange`` fixes the colour scale's ends; ``overlays`` are trace dicts drawn on top;
    the rest goes to the layout (as in ``_figure``)."""
    trace = dict(
        type="heatmap", x=list(x), y=list(y), z=np.asarray(z), colorscale=colorscale,
        zmid=zmid, colorbar=dict(title=dict(text=z_title, side="right")),
    )  # fmt: skip
    if zrange is not None:
        trace.update(zmin=zrange[0], zmax=zrange[1])
    return _figure([trace, *overlays], title, x_title, y_title, height=340,
                   **{"margin": COLORBAR_MARGIN} | layout)  # fmt: skip


@dataclass(frozen=True)
class AngleGrid:
    """Observations over angle x angular velocity, the rest of the state held at rest."""

    obs: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (theta, thetadot) -> observations
    theta_max: float
    thetadot_max: float
    note: str = ""


def _cos_sin_obs(prefix: int) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    def make(theta: np.ndarray, thetadot: np.ndarray) -> np.ndarray:
        zeros = [np.zeros_like(theta)] * prefix
        return np.stack([*zeros, np.cos(theta), np.sin(theta), thetadot], axis=-1)

    return make


def _inverted_pendulum_obs(theta: np.ndarray, thetadot: np.ndarray) -> np.ndarray:
    zeros = np.zeros_like(theta)
    return np.stack([zeros, theta, zeros, thetadot], axis=-1)  # [x, angle, x_dot, angle_dot]


ANGLE_GRIDS: dict[str, AngleGrid] = {
    "Pendulum-v1": AngleGrid(_cos_sin_obs(0), math.pi, 8.0),
    BALANCE_ID: AngleGrid(_cos_sin_obs(2), math.radians(12), 3.0, "cart at rest in the centre"),
    SWINGUP_ID: AngleGrid(_cos_sin_obs(2), math.pi, 10.0, "cart at rest in the centre"),
    "InvertedPendulum-v5": AngleGrid(
        _inverted_pendulum_obs, 0.2, 2.0, "cart at rest in the centre"
    ),
}


def angle_grid(
    agent, env_id: str, n: int = 41
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate mu(s) and Q(s, mu(s)) on an n x n grid over (angle, angular velocity).

    Returns (theta, thetadot, mu, q): two axes of cell centres and two (n, n) arrays
    indexed [thetadot, theta], the first action dimension for mu.
    """
    grid = ANGLE_GRIDS[env_id]
    theta = np.linspace(-grid.theta_max, grid.theta_max, n)
    thetadot = np.linspace(-grid.thetadot_max, grid.thetadot_max, n)
    tt, dd = np.meshgrid(theta, thetadot)
    obs = grid.obs(tt.ravel(), dd.ravel()).astype(np.float32)
    actions = agent.act_batch(obs)
    q = agent.q_values(obs, actions)
    return theta, thetadot, actions[:, 0].reshape(n, n), np.asarray(q).reshape(n, n)


def q_slice_chart(
    actions: np.ndarray, q: np.ndarray, mu: float, q_mu: float, dq_da: float
) -> go.Figure:
    """Q(s, a) over the actions a of one state, mu(s) marked and the ascent direction dQ/da."""
    span = float(np.ptp(actions)) or 1.0
    dx = 0.15 * span * float(np.sign(dq_da))
    arrow = dict(
        x=mu + dx, y=q_mu + dq_da * dx, ax=mu, ay=q_mu, xref="x", yref="y", axref="x", ayref="y",
        showarrow=True, arrowhead=3, arrowwidth=2, arrowcolor=THRESHOLD_COLOR,
        text=f"∂Q/∂a = {dq_da:.3g}",
    )  # fmt: skip
    traces = [
        scatter(actions, q, "Q(s, a)", line=dict(color=Q_COLOR)),
        scatter([mu], [q_mu], "μ(s)", "markers",
                 marker=dict(color=EVAL_COLOR, size=12, symbol="diamond")),
    ]  # fmt: skip
    return _figure(
        traces, "Q(s, ·) and where the actor's gradient points", "action a", "Q(s, a)",
        annotations=[arrow],
    )  # fmt: skip


# ----------------------------------------------------------------------------- scenes
@dataclass(frozen=True)
class Scene:
    """How to draw an environment from its physical state: moving traces over static shapes."""

    parts: Callable[[np.ndarray], list[dict]]  # state -> [{x, y}] per moving trace
    styles: tuple[dict, ...]  # one scatter style per moving trace
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    shapes: tuple[dict, ...] = ()  # static background
    dt: float = 0.02  # simulated seconds per recorded state


def _pendulum_parts(state: np.ndarray) -> list[dict]:
    theta = float(state[0])  # 0 upright, counter-clockwise positive
    tip = (-math.sin(theta), math.cos(theta))
    return [{"x": [0.0, tip[0]], "y": [0.0, tip[1]]}, {"x": [tip[0]], "y": [tip[1]]}]


def _cart_pole_parts(
    length: float, cart_w: float, cart_h: float
) -> Callable[[np.ndarray], list[dict]]:
    def parts(state: np.ndarray) -> list[dict]:
        x, theta = float(state[0]), float(state[2] if len(state) == 4 else state[1])
        tip = (x + length * math.sin(theta), length * math.cos(theta))
        w, h = cart_w / 2, cart_h / 2
        cart = {"x": [x - w, x + w, x + w, x - w, x - w], "y": [-h, -h, h, h, -h]}
        return [cart, {"x": [x, tip[0]], "y": [0.0, tip[1]]}]

    return parts


def _track(half: float) -> tuple[dict, ...]:
    rail = dict(
        type="line",
        x0=-half,
        x1=half,
        y0=0,
        y1=0,
        line=dict(color="#777777", width=2),
        layer="below",
    )
    stops = tuple(
        dict(
            type="line",
            x0=s,
            x1=s,
            y0=-0.15,
            y1=0.15,
            line=dict(color="#c83c3c", width=3),
            layer="below",
        )
        for s in (-half, half)
    )
    return (rail, *stops)


ROD = dict(mode="lines", line=dict(color="#cc9966", width=10))
BOB = dict(mode="markers", marker=dict(color="#7f5539", size=18))
CART = dict(mode="lines", fill="toself", fillcolor="#333333", line=dict(color="#333333"))

_PENDULUM = Scene(
    _pendulum_parts, (ROD, BOB), (-1.3, 1.3), (-1.3, 1.3),
    (dict(type="circle", x0=-0.05, x1=0.05, y0=-0.05, y1=0.05, fillcolor="#555555", line_width=0),),
    dt=0.05,
)  # fmt: skip
_CART_POLE = Scene(
    _cart_pole_parts(1.0, 0.5, 0.3), (CART, ROD), (-3.5, 3.5), (-1.3, 1.3), _track(2.4), dt=0.02
)
_INVERTED_PENDULUM = Scene(
    _cart_pole_parts(0.6, 0.2, 0.1), (CART, ROD), (-1.4, 1.4), (-0.8, 0.8), _track(1.0), dt=0.04
)
SCENES: dict[str, Scene] = {
    "Pendulum-v1": _PENDULUM,
    BALANCE_ID: _CART_POLE,
    SWINGUP_ID: _CART_POLE,
    "InvertedPendulum-v5": _INVERTED_PENDULUM,
}


def _scene_figure(traces: list[dict], scene: Scene, title: str, **layout) -> go.Figure:
    """The scene's static shapes and fixed, equal-scaled axes around ``traces``."""
    return go.Figure(
        data=traces,
        layout=dict(
            title=dict(text=title), height=320, margin=dict(l=10, r=10, t=40, b=10),
            showlegend=False, shapes=list(scene.shapes), uirevision=title,
            plot_bgcolor="white", xaxis=dict(range=list(scene.x_range), visible=False),
            yaxis=dict(range=list(scene.y_range), visible=False, scaleanchor="x", scaleratio=1),
            **layout,
        ),
    )  # fmt: skip


def scene_figure(env_id: str, state: np.ndarray, title: str = "") -> go.Figure:
    """One frame of ``env_id`` drawn from its physical state (see ``trainer.physical_state``)."""
    scene = SCENES[env_id]
    traces = [
        dict(type="scatter", **part, **style)
        for part, style in zip(scene.parts(state), scene.styles, strict=True)
    ]
    return _scene_figure(traces, scene, title)


def episode_animation(
    env_id: str, states: Sequence[np.ndarray], title: str = "", max_frames: int = 100
) -> go.Figure:
    """A recorded episode as a plotly animation (Play button and time slider).

    At most ``max_frames`` evenly spaced states are kept; playback runs at real time.
    """
    scene = SCENES[env_id]
    if len(states) == 0:
        return _scene_figure([], scene, title, annotations=[_centred("No finished episode yet")])
    every = max(1, math.ceil(len(states) / max_frames))
    kept = list(range(0, len(states), every))
    ms = 1000 * scene.dt * every
    fig = scene_figure(env_id, states[0], title)
    fig.frames = [go.Frame(data=scene.parts(states[i]), name=str(i)) for i in kept]
    play = dict(
        frame=dict(duration=ms, redraw=False), transition=dict(duration=0), fromcurrent=True
    )
    pause = dict(frame=dict(duration=0, redraw=False), mode="immediate")
    fig.update_layout(
        updatemenus=[dict(
            type="buttons", direction="left", x=0, y=0, xanchor="left", yanchor="top",
            pad=dict(t=30, r=10), showactive=False,
            buttons=[dict(label="▶ Play", method="animate", args=[None, play]),
                     dict(label="Pause", method="animate", args=[[None], pause])],
        )],
        sliders=[dict(
            x=0.3, len=0.7, y=0, yanchor="top", pad=dict(t=20), ticklen=0, minorticklen=0,
            font=dict(color="rgba(0,0,0,0)"),  # no tick labels: the current time says it
            currentvalue=dict(prefix="t = ", suffix=" s", font=dict(size=12, color="#444444")),
            steps=[dict(method="animate", label=f"{i * scene.dt:.1f}", args=[[str(i)], pause])
                   for i in kept],
        )],
        height=380, margin=dict(l=10, r=10, t=40, b=80),
    )  # fmt: skip
    return fig


# ------------------------------------------------------------------- looping GIF
GIF_SIZE = (360, 270)
GIF_MIN_FRAME_MS = 40  # browsers slow down faster GIF frames


def _pixels(scene: Scene, size: tuple[int, int]) -> Callable[[float, float], tuple[float, float]]:
    (x0, x1), (y0, y1) = scene.x_range, scene.y_range
    scale = min(size[0] / (x1 - x0), size[1] / (y1 - y0))
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return lambda x, y: (size[0] / 2 + (x - cx) * scale, size[1] / 2 - (y - cy) * scale)


class _Palette:
    """Colour -> palette index for drawing straight into a "P" image (no quantising)."""

    def __init__(self) -> None:
        self.colors = ["#ffffff"]

    def __call__(self, color: str) -> int:
        if color not in self.colors:
            self.colors.append(color)
        return self.colors.index(color)

    def flat(self) -> list[int]:
        return [int(c[i : i + 2], 16) for c in self.colors for i in (1, 3, 5)]


def _draw_shape(draw, shape: dict, px, ink: _Palette) -> None:
    color = ink(shape.get("line", {}).get("color") or shape.get("fillcolor", "#555555"))
    (ax, ay), (bx, by) = px(shape["x0"], shape["y0"]), px(shape["x1"], shape["y1"])
    if shape["type"] == "circle":
        draw.ellipse([min(ax, bx), min(ay, by), max(ax, bx), max(ay, by)], fill=color)
    else:
        draw.line([(ax, ay), (bx, by)], fill=color, width=int(shape["line"].get("width", 2)))


def _draw_scene(draw, scene: Scene, state: np.ndarray, px, ink: _Palette) -> None:
    """Shapes with layer "below" first, then the moving parts, then the other shapes (as plotly)."""
    for shape in scene.shapes:
        if shape.get("layer") == "below":
            _draw_shape(draw, shape, px, ink)
    for part, style in zip(scene.parts(state), scene.styles, strict=True):
        points = [px(x, y) for x, y in zip(part["x"], part["y"], strict=True)]
        if style.get("fill"):
            draw.polygon(points, fill=ink(style["fillcolor"]))
        elif style["mode"] == "markers":
            r = style["marker"]["size"] / 2
            for x, y in points:
                draw.ellipse([x - r, y - r, x + r, y + r], fill=ink(style["marker"]["color"]))
        else:
            draw.line(points, fill=ink(style["line"]["color"]), width=int(style["line"]["width"]))
    for shape in scene.shapes:
        if shape.get("layer") != "below":
            _draw_shape(draw, shape, px, ink)


def episode_gif(
    env_id: str, states: Sequence[np.ndarray], max_s: float = 6.0
) -> tuple[bytes, float]:
    """A looping GIF of a recorded episode, drawn like ``scene_figure``; returns (bytes, speed).

    It plays in real time (speed 1.0) unless that would take longer than ``max_s``
    seconds, in which case it runs faster; at most 100 frames are kept.
    """
    from PIL import Image, ImageDraw  # lazily: only pages that show a GIF need Pillow

    if len(states) == 0:
        raise ValueError("episode_gif needs at least one state")

    scene, ink = SCENES[env_id], _Palette()
    px = _pixels(scene, GIF_SIZE)
    kept = range(0, len(states), max(1, math.ceil(len(states) / 100)))
    frames = []
    for i in kept:
        image = Image.new("P", GIF_SIZE, 0)
        _draw_scene(ImageDraw.Draw(image), scene, states[i], px, ink)
        frames.append(image)
    for image in frames:
        image.putpalette(ink.flat())
    sim_ms = 1000 * scene.dt * kept.step  # simulated time per frame
    frame_ms = round(max(GIF_MIN_FRAME_MS, min(sim_ms, 1000 * max_s / len(frames))))
    out = io.BytesIO()
    # optimize=False: every frame shares the palette above, so Pillow's search for unused
    # colours (a histogram per frame, two thirds of the time) would only make the file larger
    frames[0].save(
        out, "GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0,
        optimize=False,
    )  # fmt: skip
    return out.getvalue(), sim_ms / frame_ms
