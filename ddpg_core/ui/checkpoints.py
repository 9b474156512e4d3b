"""Save the page's agent to a file, and load one back into this session: a download button
and an uploader for a page that runs ``live_trainer``.

Usage, after ``live_trainer("ddpg", ...)`` on the same page::

    checkpoint_panel("ddpg")

The download is a deferred ``st.download_button``: the checkpoint is serialised only when
the learner clicks it (never on a training tick), and only while training is paused, so
the file is a consistent snapshot (from the worker; once the worker has gone, from the
page's copy of the networks). An upload is hostile until parsed: it is first loaded in a
child process with capped memory and time (``checkpoint.check_in_child``), then here; it
replaces the trainer of this session's LiveRun (no other session sees it) when the file
is a checkpoint of the page's algorithm, environment and network settings; otherwise the
learner is told, in an ``st.error``, what is wrong and what to change. Never a traceback,
and nothing from the file (its name, its environment) is rendered as Markdown.

The widgets have keys ``<key>.download`` and ``<key>.upload``.
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass
from typing import Any

import streamlit as st
from streamlit.runtime.uploaded_file_manager import UploadedFile

from ddpg_core.agents import ALGOS, get_algo
from ddpg_core.checkpoint import (
    MAX_BYTES,
    CheckpointError,
    check_in_child,
    checkpoint_recipe,
    load_checkpoint,
    trainer_from_checkpoint,
)
from ddpg_core.config import ConfigError, from_dict, structural_changes
from ddpg_core.serve.live_run import LiveRun
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import Trainer
from ddpg_core.ui.live import live_run
from ddpg_core.ui.markup import plain
from ddpg_core.ui.widgets import _short, label

_LOG = logging.getLogger(__name__)
INTRO = (
    "**Download** saves this agent's networks, optimiser state and settings to a `.pt` "
    "file (not its replay buffer or charts). **Upload** such a file, yours or a "
    "classmate's, to carry on from that agent here, in your session only. Only weights "
    f"and numbers are read from a file, never code, and files over {MAX_BYTES // 2**20} MB "
    "are refused."
)


@dataclass(frozen=True)
class Notice:
    """What the last upload did; shown while the page still has the trainer it refers to."""

    level: str  # "success" or "error"
    text: str
    trainer: weakref.ref[TrainerView] | None  # None: the page had no trainer

    def applies_to(self, trainer: TrainerView | None) -> bool:
        return (self.trainer() if self.trainer else None) is trainer


def checkpoint_panel(key: str) -> None:
    """An expander with the download button and the uploader for live trainer ``key``."""
    with st.expander("Save or load a trained agent", icon=":material/save:"):
        st.markdown(INTRO)
        left, right = st.columns(2)
        with left:
            _download(key, live_run(key))
        with right:
            _upload(key, live_run(key))


# ----------------------------------------------------------------- download
def _download(key: str, run: LiveRun | None) -> None:
    trainer = run.view if run else None
    blocked = _why_no_download(run)
    steps = f"{trainer.steps:,} steps trained here" if trainer else "none yet"
    st.download_button(
        f"Download this agent ({steps})",
        data=run.checkpoint_bytes if trainer else b"",
        file_name=_file_name(trainer) if trainer else "agent.pt",
        mime="application/octet-stream",
        key=f"{key}.download",
        on_click="ignore",
        disabled=bool(blocked),
        icon=":material/download:",
        help="A snapshot of the agent as it is now; train more and download again for a newer one.",
    )
    if blocked:
        st.caption(blocked)
    elif run is not None and not run.alive:
        st.caption(
            "The trainer's worker has gone, so the file is made from this page's copy of the "
            "networks as last drawn, with a fresh optimiser."
        )


def _why_no_download(run: LiveRun | None) -> str:
    if run is None or run.view is None:
        return "There is no agent to save yet."
    if run.view.diverged:
        return "This agent diverged (its numbers blew up): reset and train it again to save one."
    if run.running:
        return "Pause training to download: the file is a snapshot of a paused agent."
    return ""


def _file_name(trainer: TrainerView) -> str:
    env = trainer.env_id.replace("/", "-")
    return f"{trainer.algo.name}-{env}-step{trainer.steps}.pt"


# ------------------------------------------------------------------- upload
def _notice_key(key: str) -> str:
    return f"checkpoint_panel.{key}.notice"


def _upload(key: str, run: LiveRun | None) -> None:
    st.file_uploader(
        "Load an agent from a checkpoint file (.pt)",
        type=["pt"],
        key=f"{key}.upload",
        max_upload_size=MAX_BYTES // 2**20,
        on_change=_on_upload,
        args=(key,),
        help="A file made by the download button here or by `python -m ddpg_core train --save`.",
    )
    notice: Notice | None = st.session_state.get(_notice_key(key))
    if notice and run and notice.applies_to(run.view):
        show = st.success if notice.level == "success" else st.error
        icon = ":material/check_circle:" if notice.level == "success" else None
        show(plain(notice.text, most=2_000), icon=icon)  # it quotes the file's own strings


def _on_upload(key: str) -> None:
    """The uploader's callback: runs once per new file, before the page's script."""
    file = st.session_state.get(f"{key}.upload")
    run = live_run(key)
    if file is None or run is None:
        st.session_state.pop(_notice_key(key), None)
        return
    st.session_state[_notice_key(key)] = _load_into(run, file)


def _load_into(run: LiveRun, file: UploadedFile) -> Notice:
    """Replace ``run``'s trainer with the file's agent; say what happened either way."""
    current = run.view
    if current is None:
        return Notice("error", "This page has no agent to replace: press Reset first.", None)
    try:
        data = file.getvalue()
        check_in_child(data)  # a file that would blow up takes only a child process with it
        payload = load_checkpoint(data)
        _check_fits(payload, current, run.config)
        options = dict(
            eval_every=current.eval_every, eval_episodes=current.eval_episodes,
            log_every=current.log_every, callbacks=current.callback_kinds,
        )  # fmt: skip
        loaded = trainer_from_checkpoint(payload, **options)
        loaded.configure(run.config)  # the page's live knobs, as the worker's copy will have
        text = _loaded_text(file.name, payload, loaded, loaded.evaluate()["return_mean"])
    except CheckpointError as err:
        return Notice("error", f"{file.name} was not loaded: {err}.", weakref.ref(current))
    except Exception as err:  # the page boundary: a learner sees a message, not a traceback
        _LOG.exception("loading %s", file.name)
        return Notice("error", f"{file.name} was not loaded: {err}", weakref.ref(current))
    run.replace(checkpoint_recipe(payload, **options), loaded)  # built again in a worker
    if run.view is None:  # the view could not be made: the run's error says why
        return Notice("error", f"{file.name} was not loaded: {run.error}", None)
    return Notice("success", text, weakref.ref(run.view))


def _check_fits(payload: dict[str, Any], current: TrainerView, page_config: Any) -> None:
    """Raise CheckpointError, saying what to change, unless the page can run this agent."""
    algo, env_id = payload.get("algo"), payload.get("env_id")
    if algo != current.algo.name:
        raise CheckpointError(
            f"it holds a {_title(algo)} agent and this page trains {current.algo.title}; "
            "open the lesson that trains it"
        )
    if env_id != current.env_id:
        raise CheckpointError(
            f"its agent was trained on {env_id} and this page is set to {current.env_id}; "
            f"choose {env_id} as the environment in the sidebar, then upload the file again"
        )
    try:
        config = from_dict(current.algo.config_cls, payload.get("config") or {})
    except (ConfigError, TypeError, AttributeError) as err:
        raise CheckpointError(f"its settings are not valid: {err}") from None
    different = structural_changes(page_config, config)
    if different:
        raise CheckpointError(_mismatch_text(current.algo.name, page_config, config, different))


def _title(algo: Any) -> str:
    known = ALGOS.get(algo) if isinstance(algo, str) else None
    return known.title if known else repr(algo)


def _mismatch_text(algo: str, page_config: Any, config: Any, fields: list[str]) -> str:
    """'its agent was built with network width 400-300 (here: 64-64), ...; choose ...'."""
    parts = [
        f"{label(f)} {_short(getattr(config, f))} (here: {_short(getattr(page_config, f))})"
        for f in fields
    ]
    presets = get_algo(algo).presets
    fitting = [p for p in presets if not structural_changes(get_algo(algo).config(p), config)]
    todo = f"choose the “{fitting[0]}” preset" if fitting else "set these in the sidebar"
    return (
        f"its agent was built with {', '.join(parts)}, which cannot change inside an agent; "
        f"{todo}, then upload the file again"
    )


def _loaded_text(name: str, payload: dict[str, Any], loaded: Trainer, score: float) -> str:
    warmup = getattr(loaded.config, "learning_starts", 0)
    refill = f"first refills with {warmup:,} random steps" if warmup else "starts empty"
    return (
        f"Loaded {name}: a {loaded.algo.title} agent for {loaded.env_id}, trained for "
        f"{payload.get('steps', 0):,} steps. Without exploration noise it scores {score:.1f} "
        "(Eval return). Press Train to go on: the counters restart at 0, the replay buffer "
        f"(not in the file) {refill}, and τ, γ, the noise and the learning rates follow the "
        "sidebar."
    )
