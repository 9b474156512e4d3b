"""Figure builders: the right traces, from small hand-made data."""

import io
import math
from collections import deque

import numpy as np
import pytest
from PIL import Image

from ddpg_core import viz
from ddpg_core.envs import BALANCE_ID, SWINGUP_ID
from ddpg_core.trainer import History

ENV_IDS = ("Pendulum-v1", BALANCE_ID, SWINGUP_ID, "InvertedPendulum-v5")


def _history() -> History:
    history = History(
        episodes=[{"step": s, "return": r, "length": 200} for s, r in ((200, -1500), (400, -900))],
        evals=[
            {"step": 200, "return_mean": -1200.0, "return_std": 50.0, "wall_s": 1.0,
             "q_pred": -10.0, "mc_return": -300.0},
            {"step": 400, "return_mean": -400.0, "return_std": 20.0, "wall_s": 2.0,
             "q_pred": -150.0, "mc_return": -180.0},
        ],
        noise=deque([(1, 0.1), (2, -0.2), (3, 0.05)]),
    )  # fmt: skip
    for step, loss in ((100, 5.0), (200, 2.0)):
        history.log(
            {"step": step, "critic_loss": loss, "actor_loss": -loss, "target_dist": 0.5,
             "epsilon": None}
        )  # fmt: skip
    return history


def _trace(fig, name):
    return next(t for t in fig.data if t.name == name)


def test_returns_chart_has_episodes_eval_band_and_solve_line():
    fig = viz.returns_chart(_history(), threshold=-200)
    episodes = _trace(fig, "training episode (with noise)")
    assert list(episodes.x) == [200, 400] and list(episodes.y) == [-1500, -900]
    assert list(_trace(fig, "greedy eval (mean)").y) == [-1200, -400]
    band = _trace(fig, "eval ± std")
    assert sorted(band.y) == [-1250, -1150, -420, -380]
    assert [s.y0 for s in fig.layout.shapes] == [-200]


def test_returns_chart_without_threshold_or_data_says_what_will_appear():
    fig = viz.returns_chart(History())
    assert fig.layout.shapes == ()
    assert "Press Train" in fig.layout.annotations[0].text


def test_q_vs_mc_chart_compares_prediction_with_actual_return():
    fig = viz.q_vs_mc_chart(_history())
    assert list(_trace(fig, "predicted Q(s, a)").y) == [-10, -150]
    assert list(_trace(fig, "actual discounted return").y) == [-300, -180]


def test_losses_chart_puts_critic_on_a_log_axis_above_actor():
    fig = viz.losses_chart(_history())
    critic, actor = fig.data
    assert list(critic.y) == [5, 2] and list(actor.y) == [-5, -2]
    assert critic.yaxis == "y" and actor.yaxis == "y2"
    assert fig.layout.yaxis.type == "log" and fig.layout.yaxis2.type != "log"


def test_metric_chart_skips_missing_values():
    fig = viz.metric_chart(_history(), {"epsilon": "ε", "target_dist": "dist"}, "t", "y")
    assert list(_trace(fig, "ε").x) == []
    assert list(_trace(fig, "dist").y) == [0.5, 0.5]
    assert list(viz.target_distance_chart(_history()).data[0].x) == [100, 200]


def test_noise_chart_plots_the_trace():
    trace = viz.noise_chart(_history()).data[0]
    assert list(trace.x) == [1, 2, 3] and list(trace.y) == [0.1, -0.2, 0.05]


def test_heatmap_keeps_axes_and_grid():
    z = np.arange(6).reshape(2, 3)
    trace = viz.heatmap([1, 2, 3], [10, 20], z, "t", "x", "y", zmid=0).data[0]
    assert list(trace.x) == [1, 2, 3] and list(trace.y) == [10, 20]
    assert np.array_equal(trace.z, z) and trace.zmid == 0


def test_charts_have_fixed_margins_on_every_axis_and_room_for_a_colour_bar():
    """Automatic margins make the browser measure every label and draw a chart twice."""
    heat = viz.heatmap([1, 2], [1, 2], np.eye(2), "t", "x", "y")
    losses = viz.losses_chart(_history())
    for fig in (losses, viz.returns_chart(History()), heat):
        axes = [fig.layout[name] for name in fig.layout if name.startswith(("xaxis", "yaxis"))]
        assert len(axes) >= 2 and all(axis.automargin is False for axis in axes)
        assert fig.layout.margin.autoexpand is False
    assert len([name for name in losses.layout if name.startswith("yaxis")]) == 2
    assert heat.layout.margin.r > viz.MARGIN["r"] + 50  # the colour bar sits in the margin


class AngleAgent:
    """mu(s) = the angle read back from the observation; Q = minus the speed."""

    def __init__(self, env_id):
        self.env_id = env_id

    def act_batch(self, obs):
        if self.env_id == "InvertedPendulum-v5":
            return obs[:, 1:2]
        cos, sin = obs[:, -3], obs[:, -2]
        return np.arctan2(sin, cos)[:, None]

    def q_values(self, obs, actions):
        return -obs[:, -1]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_angle_grid_builds_observations_over_angle_and_speed(env_id):
    theta, thetadot, mu, q = viz.angle_grid(AngleAgent(env_id), env_id, n=5)
    assert mu.shape == q.shape == (5, 5)
    assert np.allclose(mu[2], theta)  # each row: every angle, at one speed
    assert np.allclose(q[:, 0], -thetadot)  # each column: every speed, at one angle
    assert theta[-1] == viz.ANGLE_GRIDS[env_id].theta_max


def test_q_slice_chart_marks_mu_and_points_the_gradient_uphill():
    a = np.linspace(-2, 2, 9)
    fig = viz.q_slice_chart(a, -((a - 1) ** 2), mu=0.0, q_mu=-1.0, dq_da=2.0)
    assert list(_trace(fig, "μ(s)").x) == [0.0]
    arrow = fig.layout.annotations[0]
    assert arrow.x > arrow.ax and "2" in arrow.text  # towards larger a, where Q grows
    left = viz.q_slice_chart(a, -((a + 1) ** 2), mu=0.0, q_mu=-1.0, dq_da=-2.0)
    assert left.layout.annotations[0].x < 0


def test_pendulum_scene_draws_the_rod_from_the_pivot():
    upright = viz.scene_figure("Pendulum-v1", np.array([0.0, 0.0])).data[0]
    assert np.allclose(upright.x, [0, 0]) and np.allclose(upright.y, [0, 1])
    quarter = viz.scene_figure("Pendulum-v1", np.array([math.pi / 2, 0.0])).data[0]
    assert np.allclose(quarter.x, [0, -1]) and np.allclose(quarter.y, [0, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("env_id", "state", "length"),
    [(BALANCE_ID, (1.0, 0.0, 0.0, 0.0), 1.0), ("InvertedPendulum-v5", (0.5, 0.0), 0.6)],
)
def test_cart_pole_scenes_put_the_pole_on_the_cart(env_id, state, length):
    cart, pole = viz.scene_figure(env_id, np.array(state)).data
    x = state[0]
    assert min(cart.x) < x < max(cart.x)
    assert np.allclose(pole.x, [x, x]) and np.allclose(pole.y, [0, length])


def test_every_lesson_environment_has_a_scene_and_a_grid():
    assert set(ENV_IDS) <= set(viz.SCENES) and set(ENV_IDS) <= set(viz.ANGLE_GRIDS)


def test_episode_animation_keeps_at_most_max_frames_at_real_time():
    states = [np.array([0.01 * i, 0.0]) for i in range(200)]
    fig = viz.episode_animation("Pendulum-v1", states, "t", max_frames=50)
    assert len(fig.frames) == 50 and fig.frames[1].name == "4"
    play = fig.layout.updatemenus[0].buttons[0]
    assert play.args[1]["frame"]["duration"] == pytest.approx(4 * 50)  # 4 steps of 0.05 s
    assert len(fig.layout.sliders[0].steps) == 50


def test_episode_animation_of_nothing_says_so():
    fig = viz.episode_animation(BALANCE_ID, [])
    assert fig.frames == () and "No finished episode" in fig.layout.annotations[0].text


def test_episode_gif_loops_the_episode():
    states = [np.array([0.0, 0.0, 0.05 * i, 0.0]) for i in range(50)]
    data, speed = viz.episode_gif(SWINGUP_ID, states, max_s=10)
    gif = Image.open(io.BytesIO(data))
    assert data[:6] == b"GIF89a" and gif.n_frames == 50 and gif.info["loop"] == 0
    assert gif.info["duration"] == 40 and speed == pytest.approx(0.5)  # 20 ms steps, 40 ms floor
    first = np.array(gif.convert("RGB"))
    gif.seek(49)
    assert not np.array_equal(first, np.array(gif.convert("RGB")))  # the pole moved


def test_episode_gif_speeds_up_long_episodes():
    states = [np.array([0.01 * i, 0.0]) for i in range(200)]
    _, speed = viz.episode_gif("Pendulum-v1", states, max_s=5)  # 10 s of pendulum in 5 s
    assert speed == pytest.approx(2.0)
    with pytest.raises(ValueError, match="at least one state"):
        viz.episode_gif("Pendulum-v1", [])
