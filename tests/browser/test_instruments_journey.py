"""A learner looks inside DDPG in Chromium: steps it, reads one update's TD error and checks
that y - Q = delta, then scrubs the timeline back and sees the actor's map change."""

import re

import pytest
from conftest import App, step
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

pytestmark = pytest.mark.browser
NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def _step(app: App, times: int) -> None:
    step(app.page, times)


def _td_numbers(app: App) -> tuple[float, float, float]:
    """y, Q(s_i, a_i) and delta from the TeX source KaTeX keeps beside what it drew."""
    tex = app.page.locator("annotation", has_text=r"\delta_i = y_i").first.text_content()
    tail = tex.split("Q(s_i, a_i) =", 1)[1]
    y, q, delta = (float(v) for v in re.findall(NUMBER, tail))
    return y, q, delta


def _drawn(app: App, chart) -> bytes:
    """The chart's pixels once the page has drawn every element (again if a redraw
    replaced the chart while it was being read)."""
    for _ in range(3):
        app.page.wait_for_function(
            "document.querySelectorAll('[data-testid=stSkeleton]').length == 0"
        )
        chart.locator(".heatmaplayer image").wait_for()
        app.page.wait_for_timeout(500)  # plotly swaps the heatmap's image
        try:
            return chart.screenshot()
        except PlaywrightError:  # detached by a redraw: read the new one
            continue
    raise AssertionError("the chart kept being replaced")


def _scrub_to_start(app: App) -> None:
    """Drag the timeline's slider to its left end (pressing Home on it), and wait until the
    page draws the agent of then (a redraw in flight can take the slider's focus away)."""
    then = app.page.get_by_text("Both networks as they were at step 500")
    for _ in range(3):
        slider = app.page.get_by_role("slider", name="Show the agent at step …")
        slider.focus()
        slider.press("Home")
        app.wait_idle()
        try:
            then.wait_for(timeout=10_000)
            return
        except PlaywrightTimeoutError:
            continue
    raise AssertionError("the timeline's slider did not move back")


def test_a_learner_reads_one_update_and_scrubs_the_timeline_back(app: App):
    app.goto("ddpg")
    _step(app, 3)  # 600 steps: the warm-up is 500
    page = app.page
    page.get_by_text("Update 100, at environment step 600").wait_for()
    y, q, delta = _td_numbers(app)
    assert y - q == pytest.approx(delta, abs=1e-3 * max(1.0, abs(y)))  # 4 significant digits

    actor_map = page.locator(".js-plotly-plot").filter(has_text="Actor μ(s)").first
    before = _drawn(app, actor_map)
    page.get_by_role("button", name="Do one update").click()
    app.wait_idle()
    page.get_by_text("Update 101, at environment step 600").wait_for()
    assert _drawn(app, actor_map) != before  # the whole page shows the updated actor

    _step(app, 3)  # 1,200 steps: snapshots at 500 and 1,000
    now = _drawn(app, actor_map)
    _scrub_to_start(app)
    assert _drawn(app, actor_map) != now
    page.get_by_text("Stored states s: a uniform sample of 1,000 of 1,200").wait_for()
    app.shot("ddpg-look-inside")
    app.assert_no_exception()
