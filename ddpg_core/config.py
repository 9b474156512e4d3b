"""What every agent's config shares: validation with plain messages, help text,
parsing ``key=value`` overrides, and telling live knobs from structural ones.

A config is a frozen dataclass. Each field carries ``metadata={"help": ...}``
(shown by the command line and as slider help in the app). The class lists
in ``LIVE`` the fields a learner may change while training runs; changing any
other field means building a new agent.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Iterable
from typing import Any


class ConfigError(ValueError):
    """A setting a learner can fix; the message says what is allowed."""


def knob(default: Any, help: str) -> Any:
    """A dataclass field with its one-line help."""
    return dataclasses.field(default=default, metadata={"help": help})


def check_range(
    name: str, value: float, low: float, high: float, *, open_low=False, open_high=False
) -> None:
    """Raise ConfigError unless low <= value <= high (or strict where open)."""
    too_low = value <= low if open_low else value < low
    too_high = value >= high if open_high else value > high
    if too_low or too_high or value != value:  # the last test catches NaN
        left, right = "(" if open_low else "[", ")" if open_high else "]"
        raise ConfigError(f"{name} must be in {left}{low:g}, {high:g}{right}; got {value}")


def check_choice(name: str, value: str, choices: Iterable[str]) -> None:
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(f"{name} must be one of {', '.join(choices)}; got {value!r}")


MAX_LAYERS = 4  # hidden layers at most: the paper's networks have 2
MAX_WIDTH = 4096  # units per hidden layer at most


def check_sizes(name: str, sizes: tuple[int, ...], *, min_len: int = 1) -> None:
    if not min_len <= len(sizes) <= MAX_LAYERS or any(not 1 <= s <= MAX_WIDTH for s in sizes):
        raise ConfigError(
            f"{name} must be {min_len} to {MAX_LAYERS} layer widths between 1 and {MAX_WIDTH}; "
            f"got {shorten(sizes)}"
        )


def shorten(value: Any, most: int = 60) -> str:
    """``str(value)``, cut to ``most`` characters with an ellipsis (for a message)."""
    text = str(value)
    return text if len(text) <= most else f"{text[:most]}…"


def field_help(config_cls: type) -> dict[str, str]:
    """Field name -> help text."""
    return {f.name: f.metadata.get("help", "") for f in dataclasses.fields(config_cls)}


def _field_types(config_cls: type) -> dict[str, Any]:
    """Field name -> type, for the dataclass fields only (not ClassVars such as LIVE)."""
    hints = typing.get_type_hints(config_cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(config_cls)}


def parse_value(config_cls: type, key: str, text: str) -> Any:
    """Turn the text of ``--set key=value`` into the field's type."""
    types_ = _field_types(config_cls)
    if key not in types_:
        known = ", ".join(sorted(types_))
        raise ConfigError(f"unknown setting {key!r}; known settings: {known}")
    kind = types_[key]
    try:
        if kind is bool:
            if text.lower() not in {"true", "false", "1", "0", "yes", "no", "on", "off"}:
                raise ValueError
            return text.lower() in {"true", "1", "yes", "on"}
        if typing.get_origin(kind) is tuple:  # 64,64 or 64-64 (and 64 alone)
            if not re.fullmatch(r"\d+([,-]\d+)*", text.replace(" ", "")):
                raise ValueError
            return tuple(int(part) for part in re.split(r"[,-]", text.replace(" ", "")))
        if isinstance(kind, types.UnionType):  # "int | None" and the like
            return None if text.lower() == "none" else typing.get_args(kind)[0](text)
        return kind(text)
    except ValueError:
        raise ConfigError(f"{key} expects {_type_name(kind)}; got {text!r}") from None


def _type_name(kind: Any) -> str:
    if typing.get_origin(kind) is tuple:
        return "whole numbers, e.g. 64,64 (64-64 in a Compare variant)"
    return {bool: "true or false", int: "a whole number", float: "a number"}.get(kind, str(kind))


def parse_overrides(config_cls: type, pairs: Iterable[str]) -> dict[str, Any]:
    """["tau=0.01", "hidden_sizes=64,64"] -> {"tau": 0.01, "hidden_sizes": (64, 64)}."""
    out = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep:
            raise ConfigError(f"--set expects key=value; got {pair!r}")
        out[key.strip()] = parse_value(config_cls, key.strip(), text.strip())
    return out


def build(config_cls: type, base: Any = None, **changes: Any) -> Any:
    """A validated config: ``base`` (or the defaults) with ``changes`` applied.

    Any TypeError from a wrong field name becomes a ConfigError.
    """
    try:
        return dataclasses.replace(base, **changes) if base else config_cls(**changes)
    except TypeError as err:
        raise ConfigError(str(err).replace("__init__()", config_cls.__name__)) from None


def structural_changes(old: Any, new: Any) -> list[str]:
    """Names of the changed fields that cannot be applied to a running agent."""
    live = set(getattr(type(old), "LIVE", ()))
    return [
        f.name
        for f in dataclasses.fields(old)
        if f.name not in live and getattr(old, f.name) != getattr(new, f.name)
    ]


def to_dict(config: Any) -> dict[str, Any]:
    """JSON-friendly dict of a config (tuples become lists)."""
    return {
        k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(config).items()
    }


def from_dict(config_cls: type, data: dict[str, Any]) -> Any:
    """Inverse of ``to_dict``; unknown keys and values of the wrong kind are an error
    (ConfigError), missing keys take defaults."""
    types_ = _field_types(config_cls)
    unknown = [k for k in data if k not in types_]
    if unknown:
        raise ConfigError(f"unknown setting {shorten(unknown[0])!r}")
    return build(config_cls, **{k: _typed(k, types_[k], v) for k, v in data.items()})


def _typed(key: str, kind: Any, value: Any) -> Any:
    """``value`` as a value of field type ``kind`` (a list for a tuple), or ConfigError."""
    if typing.get_origin(kind) is tuple and isinstance(value, list | tuple):
        if len(value) <= 16 and all(_is(int, v) for v in value):  # widths or bins
            return tuple(value)
    elif isinstance(kind, types.UnionType):  # "int | None" and the like
        if value is None or any(_is(k, value) for k in typing.get_args(kind)):
            return value
    elif _is(kind, value):
        return value
    raise ConfigError(f"{key} expects {_type_name(kind)}; got {shorten(value)!r}")


def _is(kind: Any, value: Any) -> bool:
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(kind, type) and type(value) is kind
