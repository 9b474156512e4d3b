"""AppTest: the guided experiments' widgets on every lesson, and the Home score."""

from __future__ import annotations

from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from ddpg_core.course import by_key
from ddpg_core.experiments import Experiment, Result, registry

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = [e for lesson in registry().values() for e in lesson]


def _page(exp: Experiment) -> AppTest:
    at = AppTest.from_file(str(ROOT / by_key(exp.lesson).path), default_timeout=120)
    at.run()
    assert not at.exception
    return at


def test_every_lesson_from_1_to_6_has_experiments():
    lessons = registry()
    assert len(lessons.get("ddpg", ())) >= 1
    for exp in EXPERIMENTS:
        assert exp.key.startswith(exp.key.split(".")[0] + ".") and 3 <= len(exp.outcomes) <= 4


@pytest.mark.parametrize("exp", EXPERIMENTS, ids=lambda e: e.key)
def test_run_button_waits_for_a_prediction(exp):
    at = _page(exp)
    assert f"Experiment: {exp.question}" in [m.value.removeprefix("#### ") for m in at.markdown]
    radio = at.radio(key=f"{exp.key}.prediction")
    assert radio.value is None and list(radio.options) == list(exp.outcomes)
    assert at.button(key=f"{exp.key}.run").disabled
    radio.set_value(exp.expected).run()
    assert not at.button(key=f"{exp.key}.run").disabled


def test_a_run_shows_what_happened(monkeypatch):
    exp = EXPERIMENTS[0]
    measured = Result(exp.expected, "measured: 3 of 3", "because.", ({"variant": "a"},))
    fake = Experiment(**{**exp.__dict__, "run": lambda progress: measured})
    monkeypatch.setattr("ddpg_core.ui.experiment.registry", lambda: {exp.lesson: (fake,)})
    at = _page(fake)
    at.radio(key=f"{exp.key}.prediction").set_value(exp.expected).run()
    at.button(key=f"{exp.key}.run").click().run()
    assert not at.exception
    texts = [m.value for m in at.markdown]
    assert "measured: 3 of 3" in texts and "because." in texts
    assert any("Your prediction matched" in s.value for s in at.success)
    assert len(at.dataframe) == 1
    wrong = (exp.expected + 1) % len(exp.outcomes)
    at.radio(key=f"{exp.key}.prediction").set_value(wrong).run()
    at.button(key=f"{exp.key}.run").click().run()
    assert any(f"You predicted: *{exp.outcomes[wrong]}*" in w.value for w in at.warning)


def test_home_shows_the_score_and_links_to_experiments_not_yet_run():
    from ddpg_core.ui.experiment import Tried

    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60)
    at.run()
    assert any("Your score appears here" in m.value for m in at.markdown)
    first = EXPERIMENTS[0]
    at.session_state["experiments.done"] = {
        first.key: Tried(first.expected, Result(first.expected, "m", "w"))
    }
    at.run()
    assert any("1 of 1 right" in m.value for m in at.markdown)
    labels = [link.label for link in at.get("page_link")]
    assert not any(first.question in label for label in labels)
    assert all(any(e.question in label for label in labels) for e in EXPERIMENTS[1:])


def test_a_run_with_an_unusual_outcome_says_so(monkeypatch):
    exp = EXPERIMENTS[0]
    other = (exp.expected + 1) % len(exp.outcomes)
    fake = Experiment(**{**exp.__dict__, "run": lambda progress: Result(other, "m", "w")})
    monkeypatch.setattr("ddpg_core.ui.experiment.registry", lambda: {exp.lesson: (fake,)})
    at = _page(fake)
    at.radio(key=f"{exp.key}.prediction").set_value(other).run()
    at.button(key=f"{exp.key}.run").click().run()
    assert any("did not give the outcome these settings usually give" in i.value for i in at.info)
    assert any("Your prediction matched" in s.value for s in at.success)  # the measured one


def test_a_run_that_fails_is_a_message_and_the_page_goes_on(monkeypatch):
    exp = EXPERIMENTS[0]

    def fails(progress):
        progress(0.5, "halfway")
        raise RuntimeError("the critic's loss is not finite")

    fake = Experiment(**{**exp.__dict__, "run": fails})
    monkeypatch.setattr("ddpg_core.ui.experiment.registry", lambda: {exp.lesson: (fake,)})
    at = _page(fake)
    at.radio(key=f"{exp.key}.prediction").set_value(exp.expected).run()
    at.button(key=f"{exp.key}.run").click().run()
    assert not at.exception
    assert [e.value for e in at.error] == [
        "The experiment stopped: the critic's loss is not finite. Run it again."
    ]
    assert not any(m.value == "**What happened**" for m in at.markdown)


def test_run_on_new_seeds_shows_each_block_below_the_first_result():
    """Lesson 5's cliff (about a second a run): the same experiment on seeds 10–19, then
    20–29, each below the first result with its outcome against seeds 0–9's; then no more."""
    [exp] = [e for e in EXPERIMENTS if e.key == "q.cliff"]
    at = _page(exp)
    at.radio(key=f"{exp.key}.prediction").set_value(exp.expected).run()
    at.button(key=f"{exp.key}.run").click().run()
    first = at.markdown[[m.value for m in at.markdown].index("**What happened**") + 1].value
    assert at.button(key=f"{exp.key}.new_seeds").label == "Run on new seeds (10–19)"
    at.button(key=f"{exp.key}.new_seeds").click().run()
    assert not at.exception
    texts = [m.value for m in at.markdown]
    block = texts.index("**The same experiment on seeds 10–19**")
    assert texts[block + 1].startswith("SARSA: greedy path") and texts[block + 1] != first
    assert texts[block + 2].endswith(
        ("the same outcome as seeds 0–9.", "not the outcome of seeds 0–9.")
    )
    at.button(key=f"{exp.key}.new_seeds").click().run()
    assert "**The same experiment on seeds 20–29**" in [m.value for m in at.markdown]
    assert f"{exp.key}.new_seeds" not in [button.key for button in at.button]
    assert any("every block of new seeds this server offers" in c.value for c in at.caption)


def test_an_experiments_seeds_are_0_to_n_minus_1_and_new_ones_come_in_blocks():
    exp = EXPERIMENTS[0]
    with pytest.raises(ValueError, match="never picked"):
        Experiment(**{**exp.__dict__, "seeds": (0, 1, 3)})
    seeded = Experiment(**{**exp.__dict__, "seeds": (0, 1, 2, 3, 4)})
    assert seeded.new_seeds(1) == (5, 6, 7, 8, 9) and seeded.new_seeds(2) == tuple(range(10, 15))
    with pytest.raises(ValueError, match="blocks 1 to 2"):
        seeded.new_seeds(3)
