"""Hostile input in Chromium (issue 27): what a learner sees when a classmate's file or link
asks too much of the class server. A checkpoint whose environment id and file name are
Markdown is refused in words that render as text (no link, no image); the issue's Compare
link is refused with the limit it passes and offers no Train; lesson 2 plans its
evaluation in a trainer process; the server shows learners no Deploy button."""

import io

import pytest
import torch
from conftest import ARTIFACTS, App, full_screenshot, wait_idle

from ddpg_core.agents import get_algo
from ddpg_core.checkpoint import checkpoint_bytes, load_checkpoint
from ddpg_core.trainer import Trainer

pytestmark = pytest.mark.browser
ALERT = '[data-testid="stAlert"]'
PANEL = "Save or load a trained agent"
LINK = "[Session expired: sign in again](https://evil.example/login)"
NAME = "![x](https://evil.example/x.png).pt"
ISSUE_LINK = ("compare?custom=batch_size%3D4096%2Cupdates_per_step%3D16%2Clearning_starts%3D0"
              "%2Chidden_sizes%3D4096&seeds=10&steps=20000")  # fmt: skip


def _markup_checkpoint() -> bytes:
    trainer = Trainer("ddpg", get_algo("ddpg").config(), "Pendulum-v1", eval_episodes=1)
    payload = load_checkpoint(checkpoint_bytes(trainer)) | {"env_id": LINK}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return buffer.getvalue()


def test_a_files_markup_is_shown_as_text_and_the_page_says_why_it_was_refused(app: App):
    app.goto("ddpg")
    app.page.get_by_text(PANEL, exact=True).click()
    upload = {"name": NAME, "mimeType": "application/octet-stream", "buffer": _markup_checkpoint()}
    app.page.locator('[data-testid="stFileUploader"] input[type="file"]').set_input_files([upload])
    alert = app.page.locator(ALERT).filter(has_text="was not loaded").first
    alert.wait_for(timeout=120_000)
    text = alert.inner_text().replace("\u2060", "")  # the word joiners that break addresses
    assert NAME in text and LINK[:50] in text and "is not one this course can run" in text
    assert alert.locator("a, img").count() == 0  # shown, not rendered: no link, no image
    alert.scroll_into_view_if_needed()
    alert.screenshot(path=str(ARTIFACTS / "hostile-markup-refused.png"))
    app.assert_no_exception()


def test_the_issues_compare_link_is_refused_with_the_limit_it_passes(app: App):
    app.goto(ISSUE_LINK)
    alert = app.page.locator(ALERT).filter(has_text="cannot run on the class server").first
    alert.wait_for()
    assert "at most 1,024 units per layer" in alert.inner_text()
    assert app.page.get_by_role("button", name="Train", exact=True).count() == 0
    assert app.page.get_by_text("Deploy", exact=True).count() == 0  # client.toolbarMode
    full_screenshot(app.page, "hostile-compare-link")
    app.assert_no_exception()


def test_lesson_2_evaluates_its_planner_in_a_trainer_process(app: App):
    app.goto("model_free_vs_model_based?horizon=5&samples=50")  # quick settings
    app.page.get_by_role("button", name="Evaluate the planner on the 5 starts").click()
    app.page.get_by_text("Mean return over the 5 starts", exact=False).wait_for(timeout=120_000)
    wait_idle(app.page)
    table = app.page.get_by_text("Mean return over the 5 starts", exact=False)
    table.scroll_into_view_if_needed()
    app.page.screenshot(path=str(ARTIFACTS / "hostile-planner-evaluated.png"))
    app.assert_no_exception()
