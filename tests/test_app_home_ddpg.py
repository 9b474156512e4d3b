"""AppTest: the entry point and home page, the DDPG lesson, and the live-trainer mechanism.

Fragments with run_every do not tick under AppTest, so most tests train with Step;
Train's worker process is tested by syncing with it.
"""

import json
import os
import re
import signal
import time
from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from ddpg_core import results
from ddpg_core.course import LESSONS
from ddpg_core.results.cart_presets import balance_sentence
from ddpg_core.serve.live_run import SYNC_S
from ddpg_core.serve.pool import pool_size
from ddpg_core.ui import source_excerpt

ROOT = Path(__file__).resolve().parent.parent
DDPG_PAGE = str(ROOT / "pages" / "9_ddpg.py")


def _metric(at: AppTest, label: str) -> str:
    return next(m.value for m in at.metric if m.label == label)


def _steps(at: AppTest) -> int:
    return int(_metric(at, "Env steps").replace(",", ""))


@pytest.fixture
def ddpg() -> AppTest:
    at = AppTest.from_file(DDPG_PAGE, default_timeout=60)
    at.run()
    assert not at.exception
    return at


def test_app_lists_every_lesson_and_opens_home():
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60)
    at.run()
    assert not at.exception
    assert at.title[0].value == "DDPG Lab"
    links = sorted(  # two columns of lesson links (the experiment links come after them)
        (link.label for link in at.get("page_link") if link.label[0].isdigit()),
        key=lambda label: int(label.split(".")[0]),
    )
    assert links == [f"{i}. {lesson.title}" for i, lesson in enumerate(LESSONS[1:], start=1)]
    assert all((ROOT / lesson.path).exists() for lesson in LESSONS)


def test_home_demo_trained_agent_beats_random_actions():
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60)  # home is its default page
    at.run()
    assert not at.exception
    random_1 = float(_metric(at, "Return (Random actions)"))
    assert float(_metric(at, "Return (Trained DDPG agent)")) > random_1 + 300
    at.button(key="home.new_start").click().run()
    assert float(_metric(at, "Return (Random actions)")) != random_1  # a new start position


def test_home_reads_the_checkpoint_and_defines_solved():
    from ddpg_core.checkpoint import load_checkpoint

    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60)
    at.run()
    steps = load_checkpoint(ROOT / "assets" / "ddpg_pendulum_fast.pt")["steps"]
    caption = next(c.value for c in at.caption if "fast preset after" in c.value)
    assert f"after {steps:,} environment steps" in caption and "evaluation starts" in caption
    text = " ".join(m.value for m in at.markdown)
    assert "**−200**" in text and "no " in text and "official" in text
    assert "near 0 is perfect" not in text


def test_ddpg_page_has_its_knobs_with_symbols(ddpg):
    labels = {w.label for w in [*ddpg.select_slider, *ddpg.slider, *ddpg.radio, *ddpg.selectbox]}
    for label in (
        "τ (target update rate)", "γ (discount)", "σ (noise scale)",
        "α_μ (actor learning rate)", "α_Q (critic learning rate)", "N (minibatch size)",
        "replay buffer size |R|", "network width (hidden layers)", "Preset", "Environment",
    ):  # fmt: skip
        assert label in labels
    assert _steps(ddpg) == 0 and _metric(ddpg, "Last episode return") == "–"
    assert len(ddpg.latex) >= 5 and not ddpg.error


def test_ddpg_theta_knob_only_for_ou_noise(ddpg):
    ddpg.radio(key="ddpg.fast.noise").set_value("gaussian").run()
    assert "θ_OU (OU mean reversion)" not in {s.label for s in ddpg.slider}
    ddpg.radio(key="ddpg.fast.noise").set_value("ou").run()
    assert "θ_OU (OU mean reversion)" in {s.label for s in ddpg.slider}


def test_step_trains_and_a_live_knob_applies_without_a_restart(ddpg):
    ddpg.button(key="ddpg.step").click().run()
    assert _steps(ddpg) == 200 and _metric(ddpg, "Episodes") == "1"
    assert float(_metric(ddpg, "Last episode return")) < 0
    ddpg.select_slider(key="ddpg.fast.tau").set_value(0.05).run()
    assert not ddpg.info and _steps(ddpg) == 200
    ddpg.button(key="ddpg.step").click().run()
    assert _steps(ddpg) == 400
    assert ddpg.session_state["live_trainer.ddpg"].view.config.tau == 0.05


def test_structural_knob_restarts_with_a_notice(ddpg):
    ddpg.button(key="ddpg.step").click().run()
    ddpg.select_slider(key="ddpg.fast.hidden_sizes").set_value("32-32").run()
    assert "network width" in ddpg.info[0].value and "step 0" in ddpg.info[0].value
    assert _steps(ddpg) == 0
    assert ddpg.session_state["live_trainer.ddpg"].view.config.hidden_sizes == (32, 32)
    ddpg.button(key="ddpg.step").click().run()
    ddpg.radio(key="ddpg.preset").set_value("paper").run()
    assert ddpg.info[0].value.startswith("You changed preset,") and _steps(ddpg) == 0
    assert ddpg.session_state["live_trainer.ddpg"].view.config.hidden_sizes == (400, 300)


def _trained(run, steps: int, timeout_s: float = 30.0) -> int:
    """Sync the page's view until its worker has trained ``steps`` env steps."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        run.sync()
        if run.view.steps >= steps:
            break
        time.sleep(0.1)
    return run.view.steps


def test_train_runs_in_the_background_and_pause_stops_it(ddpg):
    ddpg.button(key="ddpg.train").click().run()
    assert ddpg.button(key="ddpg.train").disabled and not ddpg.button(key="ddpg.pause").disabled
    run = ddpg.session_state["live_trainer.ddpg"]
    assert _trained(run, 600) >= 600  # past the warm-up, in the worker process
    ddpg.run()  # the page draws what the worker has trained meanwhile
    assert _steps(ddpg) >= 600
    ddpg.button(key="ddpg.pause").click().run()
    paused = _steps(ddpg)
    time.sleep(0.5)
    ddpg.run()
    assert _steps(ddpg) == paused == run.view.steps
    assert not ddpg.button(key="ddpg.train").disabled


def test_the_page_draws_while_its_run_trains(ddpg):
    """A turn brings the view up to a worker that went on training in between (that the
    worker answers between two chunks is tests/test_pool.py's; how fast, bench/ws_load.py's)."""
    ddpg.button(key="ddpg.train").click().run()
    run = ddpg.session_state["live_trainer.ddpg"]
    first, drawn = _trained(run, 300), 0
    deadline = time.monotonic() + 30
    while drawn <= first and time.monotonic() < deadline:
        time.sleep(2 * SYNC_S)  # so that the next turn syncs
        with run.turn() as trainer:
            drawn = trainer.steps
    assert drawn > first and run.running
    ddpg.button(key="ddpg.pause").click().run()
    assert not run.error


def test_a_killed_trainer_process_is_reported_and_reset_recovers(ddpg):
    ddpg.button(key="ddpg.train").click().run()
    run = ddpg.session_state["live_trainer.ddpg"]
    trained = _trained(run, 300)
    os.kill(run._remote.worker.process.pid, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while run.alive and time.monotonic() < deadline:
        run.sync()
        time.sleep(0.1)
    ddpg.run()
    assert not ddpg.exception
    assert "worker process ended" in ddpg.error[0].value and "Reset" in ddpg.error[0].value
    assert _steps(ddpg) >= trained  # the charts keep the agent as it last was
    assert ddpg.button(key="ddpg.train").disabled and ddpg.button(key="ddpg.step").disabled
    ddpg.button(key="ddpg.reset").click().run()
    assert not ddpg.error and _steps(ddpg) == 0
    ddpg.button(key="ddpg.step").click().run()
    assert _steps(ddpg) == 200


def test_every_environment_trains_a_step_and_draws(ddpg):
    for env_id in ("ddpg_core/CartPoleBalance-v0", "ddpg_core/CartPoleSwingUp-v0",
                   "InvertedPendulum-v5"):  # fmt: skip
        ddpg.selectbox(key="ddpg.env").set_value(env_id).run()
        ddpg.button(key="ddpg.step").click().run()
        assert not ddpg.exception and not ddpg.error, env_id
        assert _steps(ddpg) == 200, env_id
        replay_shown = ddpg.image or "will play here" in ddpg.info[0].value  # 500-step episodes
        assert replay_shown and len(ddpg.get("plotly_chart")) == 8, env_id  # 6 + the buffer


def test_a_cart_pole_brings_the_cart_preset_its_solve_line_and_maps_of_the_pole(ddpg):
    ddpg.selectbox(key="ddpg.env").set_value("ddpg_core/CartPoleBalance-v0").run()
    assert ddpg.radio(key="ddpg.preset").value == "cart"
    ddpg.button(key="ddpg.step").click().run()
    assert not ddpg.exception and _steps(ddpg) == 200
    assert any("a mean return of 475" in c.value for c in ddpg.caption)
    measured = balance_sentence(results.load("cart_balance"))  # the committed runs, in words
    assert any(c.value == measured for c in ddpg.caption)
    ddpg.slider(key="ddpg.cart.sigma").set_value(0.5).run()  # no longer the runs measured
    assert not any(c.value == measured for c in ddpg.caption)
    ddpg.slider(key="ddpg.cart.sigma").set_value(0.3).run()
    figures = [json.loads(c.proto.spec)["layout"] for c in ddpg.get("plotly_chart")]
    actor = next(f for f in figures if f["title"]["text"].startswith("Actor μ(s)"))
    assert actor["xaxis"]["title"]["text"].startswith("pole angle θ")
    assert actor["yaxis"]["title"]["text"].startswith("pole angular velocity θ̇")
    assert any("the pole's angle θ and angular velocity θ̇" in c.value for c in ddpg.caption)
    ddpg.selectbox(key="ddpg.env").set_value("Pendulum-v1").run()
    assert ddpg.radio(key="ddpg.preset").value == "fast"  # each task its own preset
    ddpg.radio(key="ddpg.preset").set_value("paper").run()
    ddpg.selectbox(key="ddpg.env").set_value("ddpg_core/CartPoleSwingUp-v0").run()
    assert ddpg.radio(key="ddpg.preset").value == "paper"  # the paper's is kept
    assert any("a mean return of 400" in c.value for c in ddpg.caption)
    assert not any("Our runs of this preset" in c.value for c in ddpg.caption)  # the paper's
    ddpg.selectbox(key="ddpg.env").set_value("Pendulum-v1").run()
    ddpg.radio(key="ddpg.preset").set_value("cart").run()  # the cart preset elsewhere: no note
    ddpg.button(key="ddpg.step").click().run()
    assert not ddpg.exception and not ddpg.error and _steps(ddpg) == 200
    assert not any("our runs of this preset" in c.value.lower() for c in ddpg.caption)


def test_algorithm_1_shows_whole_functions_from_the_running_code(ddpg):
    outline = next(m.value for m in ddpg.markdown if m.value.startswith("**Algorithm 1"))
    assert "`DDPGAgent.critic_target`" in outline and "`Trainer._learn`" in outline
    assert ddpg.expander[0].label == "Each line beside the code that implements it"
    notes = [c.value for c in ddpg.caption if "read from the running code" in c.value]
    names = {n.split("`")[1] for n in notes}
    assert {"DDPGAgent.critic_target", "DDPGAgent.critic_loss", "DDPGAgent.actor_loss",
            "DDPGAgent.update_targets", "DDPGAgent.update", "Trainer._step"} <= names  # fmt: skip
    pointers = [c.value for c in ddpg.caption if "shown above" in c.value]
    assert len(pointers) >= 2  # execute and store point back to Trainer._step


def test_source_excerpt_is_the_whole_function_with_true_line_numbers():
    from ddpg_core.agents import DDPGAgent

    excerpt = source_excerpt(DDPGAgent.critic_target)
    first, *_, last = excerpt.text.splitlines()
    assert first == "@torch.no_grad()" and last.strip().startswith("return batch.reward")
    assert excerpt.name == "DDPGAgent.critic_target"
    lines = (ROOT / excerpt.path).read_text().splitlines()
    assert (
        lines[excerpt.first - 1].strip() == first
        and lines[excerpt.last - 1].strip() == last.strip()
    )


# ------------------------------------------------------- live_trainer on its own
def _live_script(fail: str) -> None:
    import streamlit as st

    from ddpg_core.agents import get_algo
    from ddpg_core.checkpoint import checkpoint_bytes, checkpoint_recipe, load_checkpoint
    from ddpg_core.trainer import recipe
    from ddpg_core.ui import live_trainer

    config = get_algo("ddpg").config(learning_starts=50)
    build = recipe("ddpg", "Pendulum-v1", 0, eval_episodes=1)
    if fail == "build":

        def build(cfg):  # fails here, before anything reaches a worker
            raise RuntimeError("no such robot")

    if fail == "diverged":  # a critic of NaNs: the first update's loss is not a number
        broken = build(config)
        for weight in broken.agent.critic.parameters():
            weight.data.fill_(float("nan"))
        payload = load_checkpoint(checkpoint_bytes(broken))
        build = checkpoint_recipe(payload, eval_episodes=1)

    def render(trainer):
        if fail == "render":
            raise KeyError("missing chart")
        st.write("drawn")

    live_trainer("t", build, config, render, step_size=20)


@pytest.mark.parametrize(
    ("fail", "message"),
    [("build", "Could not build the agent: no such robot"),
     ("render", "Could not draw the charts: 'missing chart'"),
     ("diverged", "Training diverged: critic loss became nan at step 51.")],
)  # fmt: skip
def test_failures_become_messages_not_tracebacks(fail, message):
    at = AppTest.from_function(_live_script, kwargs={"fail": fail}, default_timeout=30)
    at.run()
    for _ in range({"build": 0, "render": 1, "diverged": 3}[fail]):
        at.button(key="t.step").click().run()
    assert not at.exception
    shown = [e.value for e in at.error]
    assert [m for m in shown if m.startswith(message)] == shown[:1], shown  # said once
    if fail == "diverged":
        assert at.button(key="t.train").disabled and not at.button(key="t.reset").disabled


def _drawings_script() -> None:
    import streamlit as st

    from ddpg_core.agents import get_algo
    from ddpg_core.trainer import recipe
    from ddpg_core.ui import Drawing, live_trainer

    build = recipe("ddpg", "Pendulum-v1", 0, eval_episodes=1)

    def broken(trainer):
        raise KeyError("missing chart")

    drawings = [Drawing(lambda t: st.write(f"fast {t.steps}"), 1.0), Drawing(broken, 2.0),
                Drawing(lambda t: st.write(f"slow {t.steps}"), 3.0)]  # fmt: skip
    live_trainer("t", build, get_algo("ddpg").config(learning_starts=50), drawings, step_size=20)


def test_each_drawing_draws_in_order_and_one_failing_leaves_the_others():
    at = AppTest.from_function(_drawings_script, default_timeout=30)
    at.run()
    at.button(key="t.step").click().run()
    assert not at.exception
    assert [m.value for m in at.markdown if m.value.startswith(("fast", "slow"))] == [
        "fast 20",
        "slow 20",
    ]
    assert [e.value for e in at.error] == ["Could not draw the charts: 'missing chart'"]


def _two_evaluations(ddpg, first: float, second: float) -> None:
    """Give the page's trainer evaluations at steps 500 and 1,000 (after 0.4 and 1.25 s)
    with these mean returns, and run the page."""
    trainer = ddpg.session_state["live_trainer.ddpg"].view
    trainer.history.evals += [
        {"step": step, "return_mean": value, "return_std": 1.0, "wall_s": wall_s,
         "q_pred": 0.0, "mc_return": 0.0}
        for step, value, wall_s in ((500, first, 0.4), (1000, second, 1.25))
    ]  # fmt: skip
    ddpg.run()


def test_the_panel_says_when_and_how_fast_the_task_was_solved(ddpg):
    _two_evaluations(ddpg, -900.0, -150.0)
    assert [s.value for s in ddpg.success] == [
        "Solved at step 1,000: the greedy policy's mean return reached -150 (at least -200) "
        "after 1.2 s of training."
    ]
    assert not ddpg.warning


def test_the_panel_says_when_a_solved_run_has_lost_it_since(ddpg):
    _two_evaluations(ddpg, -150.0, -412.0)
    assert [s.value[:16] for s in ddpg.success] == ["Solved at step 5"]
    assert [w.value for w in ddpg.warning] == [
        "Lost since: the latest evaluation, at step 1,000, returned -412, below the line "
        "again. An agent can lose a policy it has found; keep training to see whether it "
        "finds it again."
    ]


def test_each_page_freezes_the_collector_once_after_its_first_run(monkeypatch):
    from ddpg_core.ui import entry

    calls = []
    monkeypatch.setattr(entry, "_FROZEN_AFTER", set())
    monkeypatch.setattr(entry.gc, "freeze", lambda: calls.append(1))
    for page in ("ddpg", "dqn", "ddpg", "", "dqn"):
        entry.freeze_after_first_run(page)
    assert len(calls) == 3


def _chart_script() -> None:
    import plotly.graph_objects as go
    import streamlit as st

    from ddpg_core.ui import live_chart

    made = st.session_state.setdefault("made", [])
    token = st.session_state.get("token", 0)
    live_chart("c", token, lambda: made.append(token) or go.Figure(go.Scatter(y=[token])))


def test_a_live_chart_is_made_again_only_when_what_it_shows_changed():
    at = AppTest.from_function(_chart_script, default_timeout=30)
    at.run()
    at.run()  # same token: the same figure is sent again, and the browser keeps its drawing
    assert at.session_state["made"] == [0]
    at.session_state["token"] = 1
    at.run()
    assert at.session_state["made"] == [0, 1]
    assert len(at.get("plotly_chart")) == 1


def test_learners_beyond_the_trainers_see_their_place_and_take_turns():
    pages = [AppTest.from_file(DDPG_PAGE, default_timeout=60) for _ in range(pool_size() + 1)]
    for at in pages:  # one learner more than trainer processes: two of them share one
        at.run()
        at.button(key="ddpg.train").click().run()
    runs = [at.session_state["live_trainer.ddpg"] for at in pages]
    seen: set[str] = set()
    deadline = time.monotonic() + 30
    waiting = re.compile(r"Waiting for a free trainer: \d+ ahead of you\.")
    while not ("Training now." in seen and any(map(waiting.fullmatch, seen))):
        assert time.monotonic() < deadline, seen
        for run in runs:  # every page keeps syncing, as its panel does (else it is passed over)
            run.sync()
        for at in [at for at, run in zip(pages, runs, strict=True) if run.sharing > 1][:1]:
            at.run()
            seen |= {
                c.value.split("**")[1]
                for c in at.caption
                if "**" in c.value
                and ("Waiting for a free trainer" in c.value or "Training now" in c.value)
            }
    assert seen <= {"Training now."} | {
        f"Waiting for a free trainer: {n} ahead of you." for n in range(1, len(pages))
    }, seen  # all of them may share one
    for at in pages:
        at.button(key="ddpg.pause").click().run()
        assert not at.exception
