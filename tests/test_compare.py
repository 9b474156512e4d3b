"""Comparisons of DDPG variants over seeds (``ddpg_core.compare``) and ``compare`` on the CLI."""

import json
import sys
from dataclasses import replace

import pytest

from ddpg_core.agents import get_algo
from ddpg_core.cli import main
from ddpg_core.compare import (
    NAMED,
    Comparison,
    ComparisonSpec,
    identical_pairs,
    seeds_to_separate,
    sentence,
    summary_rows,
    variant,
    verdict,
)
from ddpg_core.config import ConfigError
from ddpg_core.envs import BALANCE_ID, SWINGUP_ID
from ddpg_core.stats import improvement_estimate, iqm_estimate


def test_every_named_variant_is_a_valid_config_and_custom_ones_are_checked():
    for name in NAMED:
        assert variant(name).name == name
    assert variant("online-targets").config.target_networks is False
    assert variant("tau=0.005, sigma=0.3").config.sigma == 0.3
    with pytest.raises(ConfigError, match="unknown variant 'bogus'"):
        variant("bogus")
    with pytest.raises(ConfigError, match="tau"):
        variant("tau=7")
    with pytest.raises(ConfigError):
        variant("no_such_knob=1")


def test_a_variant_at_a_first_seed_trains_on_the_seeds_from_there():
    twin = variant("ddpg@5")
    assert (twin.name, twin.first_seed, twin.seed(2)) == ("ddpg@5", 5, 7)
    assert twin.config == variant("ddpg").config and twin.about.endswith("on seeds from 5")
    assert variant("tau=0.01@3").config.tau == 0.01
    for bad in ("ddpg@", "ddpg@-1", "ddpg@10001", "ddpg@x", "bogus@3", "ddpg@1@2"):
        with pytest.raises(ConfigError):
            variant(bad)
    spec = ComparisonSpec("Pendulum-v1", ("ddpg", "ddpg@2"), seeds=2, steps=300,
                          eval_every=300, eval_episodes=1)  # fmt: skip
    comparison = Comparison(spec)
    comparison.advance(300)
    a, b = comparison.result()["variants"]
    assert [r["seed"] for r in a["runs"]] == [0, 1] and [r["seed"] for r in b["runs"]] == [2, 3]
    assert a["final_returns"] != b["final_returns"]  # the same settings, other seeds


def test_on_the_cart_poles_the_variants_change_the_cart_preset():
    fast, cart = get_algo("ddpg").config("fast"), get_algo("ddpg").config("cart")
    assert variant("ddpg").config == fast and variant("ddpg").about == "DDPG, the fast preset"
    for env_id in (BALANCE_ID, SWINGUP_ID):
        assert variant("ddpg", env_id).config == cart
        assert variant("ddpg", env_id).about == "DDPG, the cart preset"
        assert variant("gaussian", env_id).config == cart  # the preset's own noise, sigma 0.3
        assert variant("tau-1", env_id).config == replace(cart, tau=1.0)
        assert variant("batch_size=64", env_id).config == replace(cart, batch_size=64)
        assert variant("paper", env_id).config == get_algo("ddpg").config("paper")
    comparison = Comparison(ComparisonSpec(BALANCE_ID, ("ddpg", "no-noise"), seeds=1))
    assert [v.config.gamma for v in comparison.variants] == [cart.gamma, cart.gamma]


def test_a_comparison_reports_each_variant_and_seed_and_tau_1_equals_online_targets():
    spec = ComparisonSpec("Pendulum-v1", ("tau-1", "online-targets"), seeds=2, steps=1_000)
    comparison = Comparison(spec)
    while not comparison.finished:
        comparison.advance(300)  # the last advance stops at spec.steps
    result = comparison.result()
    assert result["steps"] == 1_000
    assert [v["name"] for v in result["variants"]] == list(spec.variants)
    for v in result["variants"]:
        assert [r["seed"] for r in v["runs"]] == [0, 1]
        assert [e["step"] for e in v["runs"][0]["evals"]] == [500, 1_000]
    assert [(a, b) for a, b, _ in identical_pairs(result)] == [("tau-1", "online-targets")]
    assert comparison.run(0.1) == 0  # finished: a worker stops the job


def test_compare_on_the_command_line_writes_the_schema(tmp_path):
    out = tmp_path / "compare.json"
    args = [
        "compare",
        "--seeds",
        "2",
        "--steps",
        "600",
        "--eval-every",
        "300",
        "--eval-episodes",
        "2",
        "--variant",
        "ddpg",
        "--variant",
        "tau=1",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    data = json.loads(out.read_text())
    assert set(data) == {"env", "steps", "seeds", "wall_s", "variants", "against_first"}
    assert [v["name"] for v in data["variants"]] == ["ddpg", "tau=1"]
    run = data["variants"][1]["runs"][0]
    assert {"seed", "evals", "solved_step"} <= set(run) and run["evals"][0]["step"] == 300
    curve = data["variants"][1]["curve_iqm"]  # the learning curve's IQM, in the JSON too
    assert [p["step"] for p in curve] == [300, 600] and all(p["seeds"] == 2 for p in curve)
    assert {"name", "config", "runs", "solved", "median_solved_step", "final_returns",
            "final_return_iqm"} <= set(data["variants"][0])  # fmt: skip
    for v in data["variants"]:  # the statistics are those of the seeds' last returns
        finals = [r["evals"][-1]["return_mean"] for r in v["runs"]]
        assert v["final_returns"] == finals
        assert v["final_return_iqm"] == iqm_estimate(finals).to_dict()
    [vs_first] = data["against_first"]
    assert (vs_first["variant"], vs_first["first"]) == ("tau=1", "ddpg")
    first, later = (v["final_returns"] for v in data["variants"])
    assert vs_first["p_above"] == improvement_estimate(later, first).to_dict()


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--variant", "bogus"], "unknown variant"), (["--variant", "tau=7"], "tau must be"),
     (["--env", "Nope-v0"], "Nope"), (["--seeds", "0"], "at least 1")],
)  # fmt: skip
def test_bad_compare_input_exits_2_with_one_line(args, message, capsys):
    assert main(["compare", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_compare_on_ray_without_ray_says_how_to_install_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed
    assert main(["compare", "--ray", "--seeds", "1", "--steps", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert "requirements-ray.txt" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("p", "says"),
    [((0.5, None, None), "one seed is too few to tell them apart"),
     ((0.6, 0.2, 0.9), "on 5 seeds we cannot tell them apart"),
     ((0.96, 0.8, 1.0), "**b** ends above **a** more often than not, on 5 seeds"),
     ((0.04, 0.0, 0.2), "**b** ends below **a** more often than not, on 5 seeds"),
     ((0.0, 0.0, 0.0), "every run of **b** ended below every run of **a**, on 5 seeds")],
)  # fmt: skip
def test_the_verdict_tells_two_variants_apart_only_when_the_interval_leaves_out_a_half(p, says):
    estimate = dict(zip(("value", "low", "high"), p, strict=True))
    entry = {"variant": "b", "first": "a", "p_above": estimate}
    text = verdict(entry, 5)
    assert text.startswith("A run of **b** ends above a run of **a** with probability")
    assert says in text, text


def test_the_seed_planner_scales_two_intervals_as_one_over_the_root_of_the_seeds():
    a = {"value": -150.0, "low": -170.0, "high": -130.0}  # 40 wide on 5 seeds
    b = {"value": -180.0, "low": -220.0, "high": -140.0}  # 80 wide: they overlap
    assert seeds_to_separate(a, b, 5) == 20  # 5 x ((20 + 40) / 30)^2
    apart = {"value": -500.0, "low": -520.0, "high": -480.0}
    assert seeds_to_separate(a, apart, 5) == 5  # apart already
    same = {"value": -150.0, "low": -200.0, "high": -100.0}
    one_seed = {"value": -150.0, "low": None, "high": None}
    assert seeds_to_separate(a, same, 5) is None and seeds_to_separate(a, one_seed, 5) is None


def test_without_a_solve_line_the_sentences_and_table_speak_of_returns_only():
    evals = [{"step": 500, "return_mean": 120.0}]
    runs = [{"seed": 0, "evals": evals, "solved_step": None, "diverged_at": None}]
    v = {"name": "ddpg", "about": "", "runs": runs, "solved": 0, "median_solved_step": None,
         "final_returns": [120.0], "final_return_iqm": iqm_estimate([120.0]).to_dict()}  # fmt: skip
    result = {"env": "Walker2d-v5", "steps": 500, "seeds": 1, "variants": [v]}  # no threshold
    assert sentence(v, v, result) == (
        "**ddpg**: the IQM of its seeds' last greedy returns is 120."  # one seed: no interval
    )
    assert summary_rows(result)[0]["solved"] == "no solve line"


def test_the_curve_iqm_is_each_steps_iqm_over_the_seeds_with_its_interval():
    """Four seeds at one step: the IQM keeps the middle two ((-300 + -200) / 2); one seed at
    the next step: its value, and no interval."""
    from ddpg_core.compare import curve_iqm

    runs = [{"evals": [{"step": 500, "return_mean": r}]} for r in (-900.0, -300.0, -200.0, -100.0)]
    runs[0]["evals"].append({"step": 1_000, "return_mean": -150.0})
    first, second = curve_iqm(runs)
    assert (first["step"], first["seeds"], first["value"]) == (500, 4, -250.0)
    assert first["low"] <= first["value"] <= first["high"]
    assert second == {"step": 1_000, "seeds": 1, "value": -150.0, "low": None, "high": None}


def test_the_performance_profile_is_the_share_of_runs_at_or_above_each_return():
    from ddpg_core.viz.compare import profile_points

    xs, shares = profile_points([-100.0, -400.0, -150.0, -900.0])
    assert xs == [-900.0, -400.0, -150.0, -100.0] and shares == [1.0, 0.75, 0.5, 0.25]


def test_a_comparisons_result_is_worked_out_again_only_when_an_evaluation_comes_in():
    from ddpg_core.compare import ComparisonView

    view = ComparisonView(ComparisonSpec("Pendulum-v1", ("ddpg", "tau-1"), 2, 1_000))
    first = view.result()
    view.steps, view.wall_s = 10, 1.5  # a sync with no new evaluation
    again = view.result()
    assert again["variants"] is first["variants"] and (again["steps"], again["wall_s"]) == (10, 1.5)
    view.evals[0, 0].append({"step": 500, "return_mean": -300.0})
    assert view.result()["variants"][0]["runs"][0]["evals"] == [
        {"step": 500, "return_mean": -300.0}
    ]
