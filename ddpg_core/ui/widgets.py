"""Widgets built from a config's fields: math symbols in the labels, the field's help text.

A page lists the knobs it shows as ``Knob`` specs; ``knob_widgets`` draws them with the
current config's values and returns the learner's choices, and ``make_config`` turns
those into a validated config (or shows the validation message and returns None).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import streamlit as st

from ddpg_core.agents import get_algo
from ddpg_core.config import ConfigError, field_help
from ddpg_core.ui.links import link_choice, link_number

LABELS: dict[str, str] = {
    "tau": "τ (target update rate)",
    "gamma": "γ (discount)",
    "theta": "θ_OU (OU mean reversion)",
    "sigma": "σ (noise scale)",
    "noise": "𝒩 (exploration noise)",
    "actor_lr": "α_μ (actor learning rate)",
    "critic_lr": "α_Q (critic learning rate)",
    "lr": "α (learning rate)",
    "alpha": "α (learning rate)",
    "critic_weight_decay": "λ (critic L2 weight decay)",
    "epsilon": "ε (exploration)",
    "epsilon_start": "ε start (exploration)",
    "epsilon_end": "ε end (exploration)",
    "epsilon_decay_steps": "ε decay (steps)",
    "batch_size": "N (minibatch size)",
    "buffer_size": "replay buffer size |R|",
    "hidden_sizes": "network width (hidden layers)",
    "learning_starts": "random warm-up steps",
    "updates_per_step": "updates per env step",
    "target_update_every": "C (steps between target copies)",
    "target_copy_every": "C (updates between target copies)",
    "n_action_bins": "action bins",
    "obs_bins": "state bins",
    "init_q": "initial Q value",
    "replay": "replay buffer",
    "target_networks": "target networks",
    "target_network": "target network",
    "critic_action_layer": "critic layer where the action enters",
    "batch_norm": "batch normalisation",
}


def label(field: str) -> str:
    """The learner-facing name of a config field, with its math symbol."""
    return LABELS.get(field, field.replace("_", " "))


@dataclass(frozen=True)
class Knob:
    """One widget for one config field.

    ``options`` given: a select slider over them (a horizontal radio for text choices),
    labelled by ``fmt``; tuple options (layer widths) show and take those labels.
    Otherwise a slider from ``low`` to ``high`` in ``step`` (``fmt`` a printf format such
    as "%.3f"). Booleans always get a toggle.
    """

    field: str
    low: float | None = None
    high: float | None = None
    step: float | None = None
    options: Sequence[Any] = ()
    fmt: Callable[[Any], str] | str | None = None


def knob_help(config_cls: type, field: str) -> str:
    """The field's help text plus whether moving it restarts training."""
    text = field_help(config_cls).get(field, "")
    if field in getattr(config_cls, "LIVE", ()):
        return f"{text}. Applies while training runs."
    return f"{text}. Changing it starts a new run."


def knob_widget(config: Any, knob: Knob, key: str) -> Any:
    """Draw one knob with the config's current value; return the chosen value. The knob is
    linked (``links.py``): its field's name in the URL, ``tau=0.005``."""
    value = getattr(config, knob.field)
    common = dict(label=label(knob.field), help=knob_help(type(config), knob.field), key=key)
    if isinstance(value, bool):
        link_choice(knob.field, key, (False, True), value)
        return st.toggle(value=value, **common)
    if not knob.options:
        kind = type(value)
        low, high = kind(knob.low), kind(knob.high)
        step = None if knob.step is None else kind(knob.step)
        value = min(max(value, low), high)
        link_number(knob.field, key, low, high, value)
        return st.slider(
            min_value=low, max_value=high, value=value, step=step, format=knob.fmt, **common
        )
    options = list(knob.options) if value in knob.options else sorted([*knob.options, value])
    if all(isinstance(o, str) for o in options):
        fmt = knob.fmt or str
        link_choice(knob.field, key, options, value)
        return st.radio(
            options=options, index=options.index(value), format_func=fmt, horizontal=True, **common
        )
    fmt = knob.fmt or _short
    if any(isinstance(o, tuple) for o in options):  # a tuple value would read as a range
        by_label = {fmt(o): o for o in options}
        link_choice(knob.field, key, list(by_label), fmt(value))  # the URL holds "64-64"
        return by_label[st.select_slider(options=list(by_label), value=fmt(value), **common)]
    link_choice(knob.field, key, options, value)
    return st.select_slider(options=options, value=value, format_func=fmt, **common)


def knob_widgets(config: Any, knobs: Sequence[Knob], key_prefix: str) -> dict[str, Any]:
    """Draw every knob; return {field: value} for the config fields they set.

    Put what changes the defaults (a preset, say) in ``key_prefix``: new keys make the
    widgets start from the new config's values. Each key then keeps what the learner set
    for the rest of the session (``links.keep_settings``): back on the first preset, its
    knobs are as the learner left them.
    """
    return {k.field: knob_widget(config, k, f"{key_prefix}.{k.field}") for k in knobs}


def seed_input(key_prefix: str) -> int:
    """The seed of a lesson's trainer (widget key ``<key_prefix>.seed``, ``seed`` in the URL)."""
    link_number("seed", f"{key_prefix}.seed", 0, 10_000, 0)
    return int(
        st.number_input("Seed", 0, 10_000, 0, key=f"{key_prefix}.seed", help="Same seed, same run.")
    )


def make_config(algo: str, preset: str | None = None, **changes: Any) -> Any | None:
    """A validated config for ``algo``; on a bad value, an st.error saying why and None."""
    try:
        return get_algo(algo).config(preset, **changes)
    except ConfigError as err:
        st.error(f"That setting cannot be used: {err}")
        return None


def _short(value: Any) -> str:
    """Compact labels for select sliders: 0.0001 -> 1e-04, (64, 64) -> 64-64, 100000 -> 100k."""
    if isinstance(value, tuple):
        return "-".join(str(v) for v in value)
    if isinstance(value, float) and value != 0 and abs(value) < 1e-2:
        return f"{value:.0e}"
    if isinstance(value, int) and value >= 1000 and value % 1000 == 0:
        return f"{value // 1_000_000}M" if value % 1_000_000 == 0 else f"{value // 1000}k"
    return f"{value:g}" if isinstance(value, float) else str(value)
