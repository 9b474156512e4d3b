"""The Compare lesson in Chromium: two variants, three seeds, a short run, bands and table."""

import pytest
from conftest import assert_no_exception, wait_idle

pytestmark = pytest.mark.browser


def _metric(page, label: str) -> str:
    box = page.locator('[data-testid="stMetric"]').filter(has_text=label).first
    return box.locator('[data-testid="stMetricValue"]').inner_text()


def _slider_to(page, label: str, key: str, times: int) -> None:
    """Move a slider with its keyboard, as a learner can (``key``: ArrowLeft, Home, ...)."""
    thumb = page.locator('[data-testid="stSlider"]').filter(has_text=label).get_by_role("slider")
    thumb.focus()
    for _ in range(times):
        thumb.press(key)
    wait_idle(page)


def test_compare_two_variants_over_three_seeds(page, goto, shot):
    goto(page, "")
    page.get_by_role("link", name="Compare", exact=True).click()
    page.wait_for_selector('h1:has-text("10 · Compare")')
    wait_idle(page)
    page.get_by_role("button", name="Remove no-replay", exact=False).click()  # 2 variants left
    wait_idle(page)
    _slider_to(page, "Seeds per variant", "ArrowLeft", 2)  # 5 -> 3
    _slider_to(page, "Env steps per agent", "Home", 1)  # 2,000
    assert _metric(page, "Agents training together") == "6"
    page.get_by_role("button", name="Train", exact=True).click()
    for _ in range(240):  # 6 agents x 2,000 steps
        page.wait_for_timeout(500)
        if _metric(page, "Env steps per agent").startswith("2,000 of"):
            break
    assert _metric(page, "Env steps per agent") == "2,000 of 2,000"
    page.get_by_text("What this run shows").wait_for()
    wait_idle(page)
    returns = page.locator(".js-plotly-plot").filter(has_text="mean over seeds")
    assert returns.locator("path.js-fill").count() >= 2  # a spread band per variant
    iqm = page.locator(".js-plotly-plot").filter(has_text="IQM over seeds")
    assert iqm.locator("path.js-fill").count() >= 2  # an interval per variant (3 seeds)
    profile = page.locator(".js-plotly-plot").filter(has_text="Performance profile")
    assert profile.locator("path.js-line").count() >= 2  # a step curve per variant
    assert page.locator('[data-testid="stDataFrame"]').count() == 1
    assert page.get_by_text("online-targets solved", exact=False).count() >= 1
    assert_no_exception(page)
    shot(page, "lesson-compare")


def test_a_vs_a_the_same_variant_on_other_seeds_with_its_statistics(page, goto, shot):
    """Henderson et al.'s test as a learner takes it: A vs A, Train, then the probability
    that a run of one ends above a run of the other, and the planner's warning."""
    goto(page, "compare")
    page.wait_for_selector('h1:has-text("10 · Compare")')
    wait_idle(page)
    _slider_to(page, "Seeds per variant", "ArrowLeft", 2)  # 5 -> 3
    _slider_to(page, "Env steps per agent", "Home", 1)  # 2,000
    page.get_by_role("button", name="A vs A", exact=False).click()
    wait_idle(page)
    assert _metric(page, "Agents training together") == "6"  # ddpg and ddpg@3
    page.get_by_role("button", name="Train", exact=True).click()
    for _ in range(240):
        page.wait_for_timeout(500)
        if _metric(page, "Env steps per agent").startswith("2,000 of"):
            break
    page.get_by_text("What this run shows").wait_for()
    wait_idle(page)
    assert page.get_by_text("A run of ddpg@3 ends above a run of ddpg with probability",
                            exact=False).count() == 1  # fmt: skip
    assert page.get_by_text("the gap between them is the seeds' alone", exact=False).count() == 1
    assert page.locator('[data-testid="stSkeleton"]').count() == 0
    assert_no_exception(page)
    shot(page, "lesson-compare-a-vs-a")
