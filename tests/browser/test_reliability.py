"""A class on one server, in Chromium: every slider on the DDPG page at its minimum and at
its maximum trains without a traceback, extreme knobs end in a visible "diverged" with a
working Reset, a trained agent downloaded in one session loads in another, and a trainer
process killed mid-run is reported and Reset recovers."""

import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import ARTIFACTS, App, full_screenshot, metric, open_page, wait_idle
from playwright.sync_api import expect

from bench.appserver import children
from bench.load_test import listening_pid, loopback_port

pytestmark = pytest.mark.browser
SIDEBAR = '[data-testid="stSidebar"]'
PANEL = "Save or load a trained agent"
SUCCESS = '[data-testid="stAlertContentSuccess"]'


def _sliders(app: App):
    return app.page.locator(SIDEBAR).get_by_role("slider")


def _all_sliders_to(app: App, key: str) -> list[str]:
    """Press Home or End on every sidebar slider, one at a time; return their labels."""
    names, end = [], "min" if key == "Home" else "max"
    _sliders(app).first.wait_for()
    for i in range(_sliders(app).count()):
        slider = _sliders(app).nth(i)  # found again: each change reruns the page
        names.append(slider.get_attribute("aria-label") or str(i))
        slider.focus()
        app.page.keyboard.press(key)
        app.wait_idle()
        app.assert_no_exception()
    at_end = _sliders(app).evaluate_all(f"els => els.map(e => e.value === e.{end})")
    assert all(at_end) and len(at_end) == len(names), dict(zip(names, at_end, strict=False))
    return names


def _steps(app: App) -> int:
    return int(app.metric("Env steps").replace(",", ""))


def _click_until(app: App, button: str, done: Callable[[int], bool], timeout_s: float = 60) -> int:
    """Click a trainer button, then wait until the Env steps metric satisfies ``done``."""
    app.page.get_by_role("button", name=button, exact=True).click()
    deadline = time.monotonic() + timeout_s
    while not done(_steps(app)):
        assert time.monotonic() < deadline, f"{button}: Env steps stayed at {_steps(app)}"
        app.page.wait_for_timeout(200)
    app.wait_idle()
    return _steps(app)


def _step(app: App) -> int:
    before = _steps(app)
    return _click_until(app, "Step", lambda steps: steps > before)


def test_every_slider_at_its_minimum_then_maximum_trains_without_a_traceback(app: App):
    app.goto("ddpg")
    app.page.locator(SIDEBAR).get_by_text("Ornstein-Uhlenbeck", exact=True).click()  # shows θ
    app.wait_idle()
    for key in ("Home", "End"):
        names = _all_sliders_to(app, key)
        assert len(names) >= 9, names  # τ γ α_μ α_Q N |R| width σ θ
        assert _step(app) == 200, key
        app.assert_no_exception()
    app.shot("reliability-sliders-at-maximum")


def test_extreme_knobs_diverge_in_one_step_and_reset_recovers(app: App):
    app.goto("ddpg")
    app.page.locator(SIDEBAR).get_by_text("paper", exact=True).click()  # learns from step 64
    app.wait_idle()
    _all_sliders_to(app, "End")  # τ = 1, the largest γ and learning rates
    _step(app)
    diverged = app.page.get_by_text("Training diverged", exact=False)
    assert diverged.count() >= 1
    assert app.page.get_by_role("button", name="Step", exact=True).is_disabled()
    app.assert_no_exception()
    _click_until(app, "Reset", lambda steps: steps == 0)
    assert diverged.count() == 0
    assert _step(app) > 0  # the fresh agent trains (and diverges again: the knobs are extreme)
    app.page.locator('[data-testid="stSidebarNav"] a').first.click()  # other pages still work
    app.wait_idle()
    app.assert_no_exception()


def _open_panel(page) -> None:
    page.get_by_text(PANEL, exact=True).click()
    page.get_by_role("button", name="Download this agent", exact=False).wait_for()


def test_a_downloaded_agent_loads_in_another_session(app: App, browser, tmp_path: Path):
    app.goto("ddpg")
    for _ in range(3):
        _step(app)
    _open_panel(app.page)
    with app.page.expect_download() as download:
        app.page.get_by_role("button", name="Download this agent (600 steps trained here)").click()
    saved = tmp_path / download.value.suggested_filename
    download.value.save_as(saved)
    assert saved.name == "ddpg-Pendulum-v1-step600.pt" and saved.stat().st_size > 10_000

    other = browser.new_context(viewport={"width": 1400, "height": 1000})
    try:
        page = other.new_page()
        open_page(page, app.url, "ddpg")
        assert metric(page, "Env steps") == "0"  # a new session: its own, untrained agent
        _open_panel(page)
        page.locator('[data-testid="stFileUploader"] input[type="file"]').set_input_files(saved)
        page.locator(SUCCESS).filter(has_text=f"Loaded {saved.name}").wait_for()
        wait_idle(page)
        assert "trained for 600 steps" in page.locator(SUCCESS).inner_text()
        assert metric(page, "Eval return") != "–"
        panel = page.locator('[data-testid="stExpander"]').filter(has_text=PANEL)
        panel.scroll_into_view_if_needed()
        panel.screenshot(path=str(ARTIFACTS / "reliability-checkpoint-panel.png"))
        full_screenshot(page, "reliability-loaded")
        assert page.locator('[data-testid="stException"]').count() == 0
    finally:
        other.close()
    app.page.wait_for_timeout(500)
    assert app.page.locator(SUCCESS).count() == 0  # the upload is not in the first session
    assert app.metric("Env steps") == "600"


def test_a_killed_trainer_process_is_reported_and_reset_recovers(app: App):
    app.goto("ddpg")
    app.page.get_by_role("button", name="Train", exact=True).click()
    deadline = time.monotonic() + 60
    while _steps(app) < 300 and time.monotonic() < deadline:
        app.page.wait_for_timeout(300)
    server = listening_pid(loopback_port(app.url))
    for trainer in children(server):  # every trainer process of the server, mid-run
        os.kill(trainer, signal.SIGKILL)
    gone = app.page.get_by_text("worker process ended", exact=False)
    expect(gone).to_have_count(1, timeout=20_000)  # once, after a rerun's stale copy has gone
    assert "Press Reset" in gone.inner_text()
    assert app.page.get_by_role("button", name="Train", exact=True).is_disabled()
    app.assert_no_exception()
    _click_until(app, "Reset", lambda steps: steps == 0)  # a fresh trainer in a fresh process
    assert gone.count() == 0
    assert _step(app) > 0
    app.assert_no_exception()
