"""AppTest: every lesson's settings in its URL (ddpg_core/ui/links.py). A link restores the
widgets, a bad value gives one notice and its default, moving a widget rewrites the URL,
and the same link with the same steps trains the same History."""

from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from ddpg_core.ui.links import to_text

ROOT = Path(__file__).resolve().parent.parent

# a link per lesson with settings: every value differs from the page's default
LINKS = {
    "1_reinforcement_learning": {
        "torque": "1.5", "n_arms": "7", "epsilon": "0.3", "reward_std": "2.0",
        "initial_estimate": "5.0", "step_size": "0.1", "seed": "3",
    },
    "2_model_free_vs_model_based": {
        "method": "cem", "horizon": "30", "samples": "500", "iterations": "2", "elite_frac": "0.2",
    },
    "3_dynamic_programming": {
        "layout": "S.#G/...P/....", "slip": "0.2", "step_reward": "-0.1", "gamma": "0.95",
    },
    "4_monte_carlo_and_td": {
        "method": "nstep", "alpha": "0.3", "n": "8", "n_states": "7", "seed": "3",
        "runs": "50", "episodes": "200",
    },
    "5_q_learning": {
        "alpha": "0.5", "gamma": "0.9", "epsilon_start": "0.5", "epsilon_end": "0.1",
        "epsilon_decay_steps": "10000", "n_action_bins": "3", "angle_bins": "31",
        "velocity_bins": "9", "seed": "4", "cliff_epsilon": "0.2", "cliff_alpha": "0.3",
        "cliff_runs": "4", "cliff_seed": "2",
    },
    "6_dqn": {
        "replay": "false", "target_network": "true", "target_update_every": "10", "gamma": "0.9",
        "lr": "0.003", "epsilon_start": "0.5", "epsilon_end": "0.1",
        "epsilon_decay_steps": "5000", "n_action_bins": "5", "seed": "2", "features": "tiles",
        "tilings": "10", "fa_alpha": "0.01", "fa_seed": "3", "probe_state": "450",
        "baird_steps": "2000", "baird_alpha": "0.005", "baird_seed": "1", "baird_view": "table",
    },
    "7_policy_gradient": {
        "grid": "open", "step_reward": "-0.2", "seed": "3", "alpha": "1.0", "baseline": "false",
        "alpha_w": "0.5", "samples": "1000",
    },
    "8_dpg": {
        "replay": "true", "target_networks": "true", "tau": "0.01", "gamma": "0.9",
        "actor_lr": "0.001", "critic_lr": "0.003", "sigma": "0.4", "seed": "9", "angle": "1.0",
        "velocity": "2.5",
    },
    "9_ddpg": {
        "env": "ddpg_core/CartPoleBalance-v0", "preset": "paper", "noise": "ou", "sigma": "0.3",
        "theta": "0.3", "targets": "copy", "target_copy_every": "100", "gamma": "0.95",
        "actor_lr": "0.001", "critic_lr": "0.003", "batch_size": "32", "buffer_size": "10000",
        "hidden_sizes": "64-64", "batch_norm": "true", "seed": "5",
    },
    "10_compare": {
        "env": "ddpg_core/CartPoleBalance-v0", "variants": "ddpg,hard-copy", "seeds": "3",
        "custom": "tau=0.01", "steps": "2000", "target_copy_every": "500",
    },
    "11_applications": {"env": "InvertedPendulum-v5", "learner": "td3"},
}  # fmt: skip
SHOWN_BY_DEFAULT = {"9_ddpg": {"tau"}, "6_dqn": {"groups"}}  # hidden by the links above
NAMES = {name: set(link) | SHOWN_BY_DEFAULT.get(name, set()) for name, link in LINKS.items()}


def _page(name: str, link: dict[str, str] | None = None) -> AppTest:
    at = AppTest.from_file(str(ROOT / "pages" / f"{name}.py"), default_timeout=120)
    at.query_params.update(link or {})
    at.context["url"] = f"http://localhost:8501/{name.split('_', 1)[1]}"
    at.run()
    assert not at.exception
    return at


def _warnings(at: AppTest) -> list[str]:
    return [w.value for w in at.sidebar.warning]


def _history(at: AppTest, key: str) -> dict:
    """What the run learned, without its clock (wall_s)."""
    history = at.session_state[f"live_trainer.{key}"].view.history.to_dict()
    evals = [{k: v for k, v in e.items() if k != "wall_s"} for e in history["evals"]]
    return {**history, "evals": evals}


@pytest.mark.parametrize("name", list(LINKS))
def test_a_link_restores_every_setting_of_the_lesson(name):
    at = _page(name, LINKS[name])
    assert not _warnings(at)
    assert at.query_params == LINKS[name]  # read into every widget, written back unchanged
    copy = next(c.value for c in at.sidebar.code)
    assert copy.startswith(at.context["url"] + "?") and all(k in copy for k in LINKS[name])


@pytest.mark.parametrize("name", list(LINKS))
def test_without_a_link_the_url_gets_the_defaults(name):
    at = _page(name)
    assert not _warnings(at)
    assert at.query_params  # every shown setting, so a copied link needs no defaults
    assert set(at.query_params) <= NAMES[name]


def test_ddpg_link_sets_the_preset_widgets_and_the_ones_it_reveals():
    at = _page("9_ddpg", LINKS["9_ddpg"])
    state = at.session_state
    assert state["ddpg.preset"] == "paper" and state["ddpg.paper.theta"] == 0.3  # OU shown
    assert state["ddpg.paper.copy_every"] == 100 and state["ddpg.paper.hidden_sizes"] == "64-64"
    assert "tau" not in at.query_params  # hard copies: no τ slider, none in the URL


def test_numbers_match_an_option_however_they_are_written():
    at = _page("9_ddpg", {"tau": "5e-3", "gamma": "0.990", "buffer_size": "1e5", "seed": "7.0"})
    assert not _warnings(at)
    assert at.session_state["ddpg.fast.tau"] == 0.005 and at.session_state["ddpg.seed"] == 7
    assert at.query_params["tau"] == "0.005" and at.query_params["buffer_size"] == "100000"


def test_bad_values_give_one_notice_with_the_defaults_and_the_rest_still_applies():
    long_value, markdown = "9" * 500, "[x](http://a.b)"
    link = {"tau": "abc", "gamma": "7", "env": "../../etc", "sigma": "0.4", "seed": long_value,
            "learning_rate": "0.1", "hidden_sizes": markdown}  # fmt: skip
    at = _page("9_ddpg", link)
    (notice,) = _warnings(at)
    for shown in ("`tau=abc`", "`gamma=7`", "`env=../../etc`", "`learning_rate=0.1`",
                  f"`hidden_sizes={markdown}`", "used `0.03`", "used `Pendulum-v1`"):  # fmt: skip
        assert shown in notice, shown
    assert long_value not in notice and "`seed=" + "9" * 40 + "…`" in notice
    assert at.session_state["ddpg.fast.sigma"] == 0.4  # the valid setting applies
    assert at.query_params["tau"] == "0.03" and "learning_rate" not in at.query_params
    assert not at.error  # nothing else on the page changed


@pytest.mark.parametrize(
    ("name", "link", "shown"),
    [
        ("1_reinforcement_learning", {"n_arms": "2.5", "step_size": "0.3"}, "`n_arms=2.5`"),
        ("2_model_free_vs_model_based", {"method": "magic", "horizon": "inf"}, "`horizon=inf`"),
        ("3_dynamic_programming", {"layout": "S..x/..G"}, "`layout=S..x/..G`"),
        ("3_dynamic_programming", {"gamma": "1"}, "`gamma=1`"),
        ("4_monte_carlo_and_td", {"n_states": "4", "n": "3"}, "`n_states=4`"),
        ("5_q_learning", {"angle_bins": "8"}, "`angle_bins=8`"),
        ("5_q_learning", {"cliff_runs": "500"}, "`cliff_runs=500`"),
        ("5_q_learning", {"cliff_epsilon": "nan"}, "`cliff_epsilon=nan`"),
        ("6_dqn", {"replay": "maybe"}, "`replay=maybe`"),
        ("6_dqn", {"groups": "7", "tilings": "3"}, "`groups=7`"),
        ("7_policy_gradient", {"alpha": "0", "grid": "maze"}, "`alpha=0`"),
        ("7_policy_gradient", {"samples": "1e9"}, "`samples=1e9`"),
        ("8_dpg", {"angle": "-4"}, "`angle=-4`"),
        ("10_compare", {"variants": "ddpg,ou,paper,tau-1,gaussian,no-noise"}, "more than 5"),
        ("10_compare", {"custom": "tau=abc"}, "`custom=tau=abc`"),
        ("11_applications", {"env": "Humanoid-v5"}, "`env=Humanoid-v5`"),
    ],
    ids=[
        "rl",
        "model_based",
        "dp_layout",
        "dp_gamma",
        "prediction",
        "q_learning",
        "q_cliff_runs",
        "q_cliff_epsilon",
        "dqn",
        "dqn_linear",
        "pg",
        "pg_samples",
        "dpg",
        "compare",
        "custom",
        "applications",
    ],
)
def test_each_lesson_names_a_bad_value_and_keeps_its_default(name, link, shown):
    at = _page(name, link)
    (notice,) = _warnings(at)
    assert shown in notice
    assert set(at.query_params) <= NAMES[name]


def test_moving_a_widget_rewrites_the_url_and_a_new_preset_starts_from_its_defaults():
    at = _page("9_ddpg", {"tau": "0.01", "gamma": "0.95"})
    at.select_slider(key="ddpg.fast.gamma").set_value(0.9).run()
    assert at.query_params["gamma"] == "0.9" and at.query_params["tau"] == "0.01"
    at.radio(key="ddpg.fast.noise").set_value("ou").run()
    assert at.query_params["theta"] == to_text(at.session_state["ddpg.fast.theta"])
    at.radio(key="ddpg.preset").set_value("paper").run()  # the link is not read again
    assert at.query_params["tau"] == "0.001" and at.query_params["preset"] == "paper"
    assert not _warnings(at)


def test_the_same_link_and_steps_train_the_same_history():
    link = {"sigma": "0.4", "gamma": "0.95", "hidden_sizes": "32-32", "seed": "3"}
    runs = []
    for _ in range(2):
        at = _page("9_ddpg", link)
        for _ in range(3):  # 600 steps: past the 500-step warm-up and the first evaluation
            at.button(key="ddpg.step").click().run()
        assert not at.exception
        runs.append(_history(at, "ddpg"))
    assert runs[0]["evals"] and runs[0]["metrics"]
    assert runs[0] == runs[1]
