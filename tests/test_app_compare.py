"""AppTest: the Compare lesson (pages/10_compare.py): its widgets, and a short comparison."""

import json
import time
from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from ddpg_core.compare import Comparison, ComparisonSpec

PAGE = str(Path(__file__).resolve().parent.parent / "pages" / "10_compare.py")


def _metric(at: AppTest, label: str) -> str:
    return next(m.value for m in at.metric if m.label == label)


@pytest.fixture
def page() -> AppTest:
    at = AppTest.from_file(PAGE, default_timeout=60)
    at.run()
    assert not at.exception
    return at


def test_the_default_comparison_is_three_variants_of_five_seeds(page):
    assert page.multiselect(key="compare.variants").value == ["ddpg", "online-targets", "no-replay"]
    assert _metric(page, "Agents training together") == "15"
    assert _metric(page, "Env steps per agent") == "0 of 6,000"
    assert not page.button(key="compare.train").disabled
    assert page.button(key="compare.pause").disabled
    assert page.selectbox(key="compare.env").value == "Pendulum-v1"


def test_fewer_than_two_variants_asks_for_more(page):
    page.multiselect(key="compare.variants").set_value(["ddpg"]).run()
    assert "Pick 2 to 5 variants" in page.warning[0].value
    assert not [b for b in page.button if b.key == "compare.train"]


def test_a_custom_variant_is_checked_and_added(page):
    page.text_input(key="compare.custom").set_value("tau=abc").run()
    assert not page.exception
    assert "custom variant was not added" in page.error[0].value and "tau" in page.error[0].value
    assert _metric(page, "Agents training together") == "15"
    page.text_input(key="compare.custom").set_value("tau=0.005,sigma=0.3").run()
    assert not page.error and _metric(page, "Agents training together") == "20"


def test_a_vs_a_puts_the_first_variant_beside_itself_on_the_next_seeds(page):
    page.multiselect(key="compare.variants").set_value(["hard-copy", "ddpg"]).run()
    page.select_slider(key="compare.copy_every").set_value(500).run()
    page.button(key="compare.a_vs_a").click().run()
    assert not page.exception and not page.error
    assert page.multiselect(key="compare.variants").value == ["hard-copy"]
    assert page.text_input(key="compare.custom").value == "target_copy_every=500@5"
    run = page.session_state["live_comparison.compare"]
    assert run.config.variants == ("target_copy_every=500", "target_copy_every=500@5")
    assert _metric(page, "Agents training together") == "10"


def test_the_seed_planner_says_an_a_vs_a_gap_is_the_seeds_alone():
    from ddpg_core.ui.compare import _apart_line

    iqm = {"value": -150.0, "low": -170.0, "high": -130.0}
    first = {"name": "ddpg", "config": {"tau": 0.03}, "final_return_iqm": iqm}
    twin = {"name": "ddpg@5", "config": {"tau": 0.03},
            "final_return_iqm": {"value": -160.0, "low": -180.0, "high": -140.0}}  # fmt: skip
    assert "the seeds' alone" in _apart_line(twin, first, 5)
    other = twin | {"name": "tau-1", "config": {"tau": 1.0}}
    assert "if the gap between their IQMs is real, about 80 seeds" in _apart_line(other, first, 5)


def test_the_hard_copy_interval_shows_only_with_the_hard_copy_variant(page):
    assert not [s for s in page.select_slider if s.key == "compare.copy_every"]
    page.multiselect(key="compare.variants").set_value(["ddpg", "hard-copy"]).run()
    page.select_slider(key="compare.copy_every").set_value(500).run()
    run = page.session_state["live_comparison.compare"]
    assert run.config.variants == ("ddpg", "target_copy_every=500")


def test_a_short_comparison_trains_in_a_worker_and_matches_a_headless_one(page):
    page.multiselect(key="compare.variants").set_value(["ddpg", "tau-1"]).run()
    page.slider(key="compare.seeds").set_value(2).run()
    page.select_slider(key="compare.steps").set_value(2_000).run()
    page.button(key="compare.train").click().run()
    run = page.session_state["live_comparison.compare"]
    deadline = time.monotonic() + 120
    while not run.view.finished and time.monotonic() < deadline:
        run.sync()
        time.sleep(0.5)
    page.run()
    assert not page.exception and not page.error
    assert _metric(page, "Env steps per agent") == "2,000 of 2,000"
    assert page.button(key="compare.train").disabled  # finished: Reset starts again
    shown = page.session_state["live_comparison.compare"].view.result()
    headless = Comparison(ComparisonSpec("Pendulum-v1", ("ddpg", "tau-1"), 2, 2_000))
    headless.advance(2_000)
    for a, b in zip(shown["variants"], headless.result()["variants"], strict=True):
        assert [[e["return_mean"] for e in r["evals"]] for r in a["runs"]] == [
            [e["return_mean"] for e in r["evals"]] for r in b["runs"]
        ]
    sentences = "\n".join(m.value for m in page.markdown)
    assert "**ddpg** solved" in sentences and "**tau-1** solved" in sentences
    assert "A run of **tau-1** ends above a run of **ddpg** with probability" in sentences
    assert "the IQM of its seeds' last greedy returns is" in sentences
    assert any("interquartile mean" in c.value for c in page.caption)
    charts = {chart.proto.spec and json.loads(chart.proto.spec)["layout"]["title"]["text"]
              for chart in page.get("plotly_chart")}  # fmt: skip
    assert {
        "Greedy return: IQM over seeds, and its 95 % interval",
        "Performance profile: share of seeds whose last return is at least x",
    } <= charts
    # the seed planner: half as wide intervals take four times the seeds (2 -> 8)
    assert page.select_slider(key="compare.narrower").value == 2
    plan = page.button(key="compare.plan")
    assert plan.label == "Use 8 seeds per variant"
    plan.click().run()
    assert page.slider(key="compare.seeds").value == 8
    assert "new comparison starts from step 0" in page.info[0].value
    assert _metric(page, "Env steps per agent") == "0 of 2,000"
