"""AppTest: the DDPG page on a shared classroom server. Checkpoints load into one session
and act like the original; bad files are refused in words; sessions are private; the page
trains the same History as a headless Trainer and the CLI; extreme knobs diverge visibly,
Reset recovers and the other pages still render."""

import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
import streamlit as st
import torch
from streamlit.testing.v1 import AppTest
from streamlit.testing.v1.element_tree import Widget

from ddpg_core import cli
from ddpg_core.agents import get_algo
from ddpg_core.checkpoint import checkpoint_bytes
from ddpg_core.course import LESSONS
from ddpg_core.serve import snapshot
from ddpg_core.serve.snapshot import TrainerView
from ddpg_core.trainer import Trainer

ROOT = Path(__file__).resolve().parent.parent
DDPG_PAGE = str(ROOT / "pages" / "9_ddpg.py")
OBS = np.random.default_rng(7).uniform(-1, 1, (64, 3)).astype(np.float32)  # Pendulum: cos, sin, θ̇
DEFAULTS = get_algo("ddpg").config()  # the fast preset the page opens with
STEP = 200  # env steps per press of Step


def _metric(at: AppTest, label: str) -> str:
    return next(m.value for m in at.metric if m.label == label)


def _steps(at: AppTest) -> int:
    return int(_metric(at, "Env steps").replace(",", ""))


def _trainer(at: AppTest) -> TrainerView:
    return at.session_state["live_trainer.ddpg"].view


def _read(markdown: str) -> str:
    """A notice as the learner reads it: the page escapes every mark of a file's strings
    and breaks addresses with invisible word joiners (``ui/markup.py``)."""
    return re.sub(r"\\(.)", r"\1", markdown).replace("\u2060", "")


def _ok(at: AppTest) -> AppTest:
    assert not at.exception, at.exception
    return at


def _upload(at: AppTest, name: str, data: bytes) -> AppTest:
    return _ok(at.file_uploader(key="ddpg.upload").upload(name, data).run())


@pytest.fixture
def ddpg() -> AppTest:
    return _ok(AppTest.from_file(DDPG_PAGE, default_timeout=60).run())


@pytest.fixture(scope="module")
def trained() -> Trainer:
    """Made headlessly, with the page's default settings, past the random warm-up."""
    trainer = Trainer("ddpg", DEFAULTS, "Pendulum-v1", 4, eval_every=10_000)
    trainer.run(steps=DEFAULTS.learning_starts + 100)
    return trainer


# ---------------------------------------------------------------- checkpoints
def test_uploaded_checkpoint_acts_like_the_original(ddpg, trained):
    before = _trainer(ddpg)
    _upload(ddpg, "agent.pt", checkpoint_bytes(trained))
    loaded = _trainer(ddpg)
    assert loaded is not before and not ddpg.error
    np.testing.assert_array_equal(loaded.agent.act_batch(OBS), trained.agent.act_batch(OBS))
    text = _read(ddpg.success[0].value)
    assert "agent.pt" in text and "DDPG" in text and "Pendulum-v1" in text
    assert f"trained for {trained.steps:,} steps" in text
    assert _metric(ddpg, "Eval return") != "–"  # the loaded actor was evaluated at once
    _ok(ddpg.button(key="ddpg.step").click().run())
    assert _steps(ddpg) == STEP and _trainer(ddpg) is loaded  # it trains on from the file
    run = ddpg.session_state["live_trainer.ddpg"]  # the worker's copy was evaluated at load too
    assert run.apply("count", snapshot.mark)["evals"] == snapshot.mark(loaded)["evals"] == 1


def test_the_pages_download_loads_into_another_session_with_the_same_actions(monkeypatch):
    made = []  # what the page hands its download button (a callable: made on click)
    real = st.download_button
    spy = lambda *args, **kwargs: made.append(kwargs["data"]) or real(*args, **kwargs)  # noqa: E731
    monkeypatch.setattr(st, "download_button", spy)
    one, two = (_ok(AppTest.from_file(DDPG_PAGE, default_timeout=60).run()) for _ in range(2))
    for _ in range(DEFAULTS.learning_starts // STEP + 1):  # past the warm-up: it has learned
        _ok(one.button(key="ddpg.step").click().run())
    _upload(two, "from-one.pt", made[-1]())
    assert two.success and _trainer(two) is not _trainer(one)
    np.testing.assert_array_equal(
        _trainer(two).agent.act_batch(OBS), _trainer(one).agent.act_batch(OBS)
    )


def _pickle_payload() -> bytes:
    class Payload:
        def __reduce__(self):  # what a malicious file does: call something when loaded
            return (print, ("owned",))

    buffer = io.BytesIO()
    torch.save({"format": "ddpg-lab-checkpoint", "agent": Payload()}, buffer)
    return buffer.getvalue()


def _other(algo: str, env_id: str = "Pendulum-v1", preset: str | None = None) -> bytes:
    return checkpoint_bytes(Trainer(algo, get_algo(algo).config(preset), env_id, 0))


@pytest.mark.parametrize(
    ("make_bytes", "says"),
    [
        (lambda good: b"just some text, named .pt", "not a file written by torch.save"),
        (lambda good: good[: len(good) // 2], "truncated or damaged"),
        (lambda good: _pickle_payload(), "pickled Python objects"),
        (lambda good: _other("dqn"), "holds a DQN agent"),
        (lambda good: _other("ddpg", "ddpg_core/CartPoleBalance-v0"), "environment"),
        (lambda good: _other("ddpg", preset="paper"), "choose the “paper” preset"),
    ],
    ids=["text", "truncated", "pickle", "other-algo", "other-env", "other-networks"],
)  # fmt: skip
def test_bad_files_are_refused_in_words(ddpg, trained, make_bytes, says, capsys, monkeypatch):
    # the upload's child process refuses as load_checkpoint does (tests/test_hostile.py);
    # here the page's own words, without a fresh interpreter per file
    monkeypatch.setattr("ddpg_core.ui.checkpoints.check_in_child", lambda data: None)
    before = _trainer(ddpg)
    _upload(ddpg, "found.pt", make_bytes(checkpoint_bytes(trained)))
    errors = [_read(e.value) for e in ddpg.error]
    assert len(errors) == 1 and errors[0].startswith("found.pt was not loaded: "), errors
    assert says in errors[0] and not ddpg.success
    assert _trainer(ddpg) is before  # the page keeps its own agent
    assert "owned" not in capsys.readouterr().out  # nothing from the file ran
    _ok(ddpg.button(key="ddpg.step").click().run())
    assert _steps(ddpg) == STEP


# -------------------------------------------------------------------- privacy
def test_two_sessions_are_independent(trained):
    one, two = (_ok(AppTest.from_file(DDPG_PAGE, default_timeout=60).run()) for _ in range(2))
    _ok(one.select_slider(key="ddpg.fast.tau").set_value(0.05).run())
    _ok(one.button(key="ddpg.step").click().run())
    _upload(one, "mine.pt", checkpoint_bytes(trained))
    _ok(one.button(key="ddpg.step").click().run())
    _ok(two.run())
    assert _steps(two) == 0 and _trainer(two) is not _trainer(one)
    assert two.select_slider(key="ddpg.fast.tau").value == DEFAULTS.tau != 0.05
    assert two.file_uploader(key="ddpg.upload").value is None and not two.success
    assert _trainer(two).config.tau == DEFAULTS.tau
    _ok(two.button(key="ddpg.step").click().run())
    _ok(one.run())
    assert _steps(one) == STEP and _steps(two) == STEP
    assert _trainer(one).config.tau == 0.05 and one.success  # still its own loaded agent


# ---------------------------------------------------------------- determinism
def _without_wall_s(history: dict) -> dict:
    evals = [{k: v for k, v in e.items() if k != "wall_s"} for e in history["evals"]]
    return {**history, "evals": evals}


def test_page_trains_the_same_history_as_a_headless_trainer_and_the_cli(ddpg, tmp_path):
    ddpg.number_input(key="ddpg.seed").set_value(3)
    _ok(ddpg.select_slider(key="ddpg.fast.tau").set_value(0.01).run())
    page = _trainer(ddpg)
    presses = max(DEFAULTS.learning_starts, page.eval_every) // STEP + 1  # learn, and evaluate
    for _ in range(presses):
        _ok(ddpg.button(key="ddpg.step").click().run())
    steps = presses * STEP
    assert page.steps == steps and page.history.evals and page.history.metrics
    config = get_algo("ddpg").config(tau=0.01)
    headless = Trainer("ddpg", config, "Pendulum-v1", 3, eval_every=page.eval_every,
                       eval_episodes=page.eval_episodes)  # fmt: skip
    headless.run(steps=steps)
    assert _without_wall_s(page.history.to_dict()) == _without_wall_s(headless.history.to_dict())

    out = tmp_path / "run.json"
    argv = [
        "train", "--steps", str(steps), "--seed", "3", "--set", "tau=0.01", "--out", str(out),
        "--eval-every", str(page.eval_every), "--eval-episodes", str(page.eval_episodes),
    ]  # fmt: skip
    assert cli.main(argv) == 0
    run = json.loads(out.read_text())
    episodes = [{"step": e["step"], "return": e["return"]} for e in page.history.episodes]
    assert run["episodes"] == episodes and run["metrics"] == page.history.metrics
    assert _without_wall_s(run)["evals"] == _without_wall_s(page.history.to_dict())["evals"]


# ----------------------------------------------------------------- divergence
def _push_to_extremes(at: AppTest) -> None:
    """Paper preset (learning starts after 64 steps), the largest τ, γ and learning rates."""
    _ok(at.radio(key="ddpg.preset").set_value("paper").run())
    for field in ("tau", "gamma", "actor_lr", "critic_lr"):
        knob = at.select_slider(key=f"ddpg.paper.{field}")
        knob.set_value(knob.options[-1])
    _ok(at.run())


def test_extreme_knobs_diverge_visibly_reset_recovers_and_other_pages_render():
    at = _ok(AppTest.from_file(str(ROOT / "app.py"), default_timeout=90).run())
    _ok(at.switch_page("pages/9_ddpg.py").run())
    _push_to_extremes(at)
    config = at.session_state["live_trainer.ddpg"].config  # handed to the trainer at Step
    assert (config.tau, config.actor_lr, config.critic_lr) == (1.0, 1e-2, 1e-2)
    _ok(at.button(key="ddpg.step").click().run())  # one chunk of STEP env steps
    assert _trainer(at).diverged
    assert any(e.value.startswith("Training diverged") for e in at.error)
    assert at.button(key="ddpg.step").disabled and at.button(key="ddpg.train").disabled
    _ok(at.button(key="ddpg.reset").click().run())
    assert _steps(at) == 0 and not at.error and not at.button(key="ddpg.step").disabled
    for lesson in LESSONS:
        _ok(at.switch_page(lesson.path).run())
        title = "DDPG Lab" if lesson is LESSONS[0] else lesson.title  # home's title is the app's
        assert title in at.title[0].value and not at.error, lesson.path


def _widget_keys(node) -> set[str]:
    """The user keys of every widget under ``node`` (AppTest's element tree)."""
    own = {node.key} if isinstance(node, Widget) and node.key else set()
    return own.union(*(_widget_keys(child) for child in getattr(node, "children", {}).values()))


def test_every_widget_key_of_a_page_starts_with_its_lessons_key():
    """One lesson identity (``course.Lesson.key``): no page's widgets can collide with
    another's in the session, and a key says which lesson it belongs to."""
    at = _ok(AppTest.from_file(str(ROOT / "app.py"), default_timeout=90).run())
    for lesson in LESSONS:
        _ok(at.switch_page(lesson.path).run())
        keys = _widget_keys(at.main) | _widget_keys(at.sidebar)
        assert keys, lesson.path
        assert {k for k in keys if not k.startswith(f"{lesson.key}.")} == set(), lesson.path
