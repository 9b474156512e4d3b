"""Scenes: an environment drawn from its physical state, as a figure, an animation or a GIF.

``scene_figure`` draws one state and ``episode_animation`` a recorded episode (with Play
and a time slider) for the pendulum, the pymunk cart-poles and MuJoCo's
InvertedPendulum; ``episode_gif`` draws the same scene into a looping GIF that plays by
itself (for a panel that refreshes while training runs).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go

from ddpg_core.envs import BALANCE_ID, SWINGUP_ID, CartPoleEnv
from ddpg_core.viz.figure import SCENE_MARGIN, figure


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
    _cart_pole_parts(1.0, 0.5, 0.3),
    (CART, ROD),
    (-3.5, 3.5),
    (-1.3, 1.3),
    _track(2.4),
    dt=CartPoleEnv.dt,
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


def _scene_layout(scene: Scene) -> dict:
    """Layout entries for a scene: its static shapes, fixed equal-scaled axes, no legend."""
    return dict(
        margin=SCENE_MARGIN, showlegend=False, shapes=list(scene.shapes), plot_bgcolor="white",
        xaxis=dict(range=list(scene.x_range), visible=False),
        yaxis=dict(range=list(scene.y_range), visible=False, scaleanchor="x", scaleratio=1),
    )  # fmt: skip


def scene_figure(env_id: str, state: np.ndarray, title: str = "") -> go.Figure:
    """One frame of ``env_id`` drawn from its physical state (see ``envs.physical_state``)."""
    scene = SCENES[env_id]
    traces = [
        dict(type="scatter", **part, **style)
        for part, style in zip(scene.parts(state), scene.styles, strict=True)
    ]
    return figure(traces, title, **_scene_layout(scene))


def episode_animation(
    env_id: str, states: Sequence[np.ndarray], title: str = "", max_frames: int = 100
) -> go.Figure:
    """A recorded episode as a plotly animation (Play button and time slider).

    At most ``max_frames`` evenly spaced states are kept; playback runs at real time.
    """
    scene = SCENES[env_id]
    if len(states) == 0:
        return figure([], title, note="No finished episode yet", **_scene_layout(scene))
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
        height=380, margin=SCENE_MARGIN | dict(b=80),  # room for Play and the slider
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
