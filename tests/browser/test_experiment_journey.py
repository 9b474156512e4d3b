"""A learner's journey through the guided experiments in Chromium: on every lesson that has
them, pick a prediction for its quickest experiment, run it, read what happened; then
Home shows the score."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

from ddpg_core.course import by_key
from ddpg_core.experiments import registry

pytestmark = pytest.mark.browser

QUICKEST = {lesson: min(exps, key=lambda e: e.seconds) for lesson, exps in registry().items()}


def _block(page, exp):
    """The bordered block of one experiment (the innermost container holding its question)."""
    blocks = page.locator('[data-testid="stVerticalBlock"]')
    return blocks.filter(has_text=f"Experiment: {exp.question}").last


@pytest.mark.parametrize("key", list(QUICKEST))
def test_predict_run_and_read_what_happened(app, key):
    exp = QUICKEST[key]
    app.goto(by_key(key).url_path)
    block = _block(app.page, exp)
    run = block.get_by_role("button", name="Run the experiment")
    block.scroll_into_view_if_needed()
    expect(run).to_be_disabled()
    block.get_by_text(exp.outcomes[exp.expected], exact=True).click()
    expect(run).to_be_enabled(timeout=30_000)
    run.click()
    verdict = block.get_by_text("That is:")
    expect(verdict).to_be_visible(timeout=8 * 60_000)  # a few runs of training, on a busy CPU
    assert any(outcome in verdict.inner_text() for outcome in exp.outcomes)
    expect(block.get_by_text("What happened")).to_be_visible()
    app.assert_no_exception()
    app.shot(f"experiment-{exp.key}")
    nav = app.page.locator('[data-testid="stSidebarNav"]')
    nav.get_by_text("Home", exact=True).click()  # same tab, same session
    expect(app.page.get_by_text("1 of 1 right")).to_be_visible(timeout=30_000)


def test_run_on_new_seeds_shows_the_same_experiment_on_seeds_not_seen(app):
    """Lesson 5's cliff: after its result, Run on new seeds gives seeds 10–19 below it, with
    its outcome against seeds 0–9's, and the button moves on to 20–29."""
    [exp] = [e for e in registry()["q"] if e.key == "q.cliff"]
    app.goto(by_key("q").url_path)
    block = _block(app.page, exp)
    block.scroll_into_view_if_needed()
    block.get_by_text(exp.outcomes[exp.expected], exact=True).click()
    run = block.get_by_role("button", name="Run the experiment")
    expect(run).to_be_enabled(timeout=30_000)
    run.click()
    again = block.get_by_role("button", name="Run on new seeds (10–19)")
    expect(again).to_be_visible(timeout=2 * 60_000)
    again.click()
    expect(block.get_by_text("The same experiment on seeds 10–19")).to_be_visible(timeout=120_000)
    expect(block.get_by_text("outcome", exact=False).filter(has_text="seeds 0–9.")).to_be_visible()
    expect(block.get_by_role("button", name="Run on new seeds (20–29)")).to_be_visible()
    app.assert_no_exception()
    app.shot("experiment-new-seeds")
