"""Tests for ddpg_core.envs: the pymunk cart-pole, its registration and the discrete views."""

from __future__ import annotations

import importlib
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import ddpg_core.envs
from ddpg_core.envs import (
    BALANCE_ID,
    PENDULUM_VECTOR_ID,
    SWINGUP_ID,
    AngleObservation,
    CartPoleEnv,
    DiscretizeAction,
    DiscretizeObservation,
    PendulumAngleObservation,
    make_env,
)
from ddpg_core.envs.vector import PendulumArrays, PendulumVectorEnv
from ddpg_core.evaluation import solve_threshold

CARTPOLE_IDS = [BALANCE_ID, SWINGUP_ID]


def cartpole(env_id: str, **kwargs) -> CartPoleEnv:
    return gym.make(env_id, **kwargs).unwrapped


def wrap_angle(theta: float) -> float:
    return (theta + math.pi) % (2 * math.pi) - math.pi


class SpacesOnly(gym.Env):
    """An environment that only has spaces: enough to build wrappers around."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space, self.action_space = observation_space, action_space


# ---- cart-pole: API ----------------------------------------------------------------------


@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_check_env_passes_with_warnings_as_errors(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Velocities have no physical bound, so their Box bounds are +-inf (as in gymnasium's
        # CartPole-v1 and MuJoCo envs); check_env remarks on that and on nothing else.
        warnings.filterwarnings("ignore", message=r".*Box observation space (min|max)imum")
        check_env(env.unwrapped)


def test_registration():
    balance, swingup = gym.spec(BALANCE_ID), gym.spec(SWINGUP_ID)
    assert balance.max_episode_steps == swingup.max_episode_steps == 500
    assert balance.reward_threshold == 475
    assert swingup.reward_threshold == 400  # 80 % of the most a swing-up can earn
    assert gym.make(SWINGUP_ID).unwrapped.task == "swingup"
    importlib.reload(ddpg_core.envs)  # registering again must not fail


def test_bad_task_is_refused():
    with pytest.raises(ValueError, match="task must be"):
        CartPoleEnv(task="juggle")


# ---- cart-pole: physics ------------------------------------------------------------------


@pytest.mark.parametrize(("theta", "action"), [(0.3, 0.0), (0.3, 1.0), (2.0, -1.0), (-1.0, 0.5)])
def test_one_step_matches_cart_pole_equations(theta, action):
    """From rest, velocities after one step = accelerations of the textbook equations * dt."""
    env = CartPoleEnv("balance")
    M, m, g, h = env.cart_mass, env.pole_mass, env.gravity, env.pole_length / 2
    force = action * env.force_mag
    # h: hinge to the rod's centre of mass; 4/3 m h^2: the rod's moment of inertia at the hinge
    # (M + m) x'' + m h cos(th) th'' = F  and  m h cos(th) x'' + 4/3 m h^2 th'' = m g h sin(th)
    lhs = [[M + m, m * h * math.cos(theta)], [m * h * math.cos(theta), 4 / 3 * m * h * h]]
    x_acc, theta_acc = np.linalg.solve(lhs, [force, m * g * h * math.sin(theta)])

    env.state = (0.0, 0.0, theta, 0.0)
    env.step(np.array([action], dtype=np.float32))
    _, x_dot, _, theta_dot = env.state
    np.testing.assert_allclose([x_dot, theta_dot], [x_acc * env.dt, theta_acc * env.dt], rtol=0.01)


def test_pole_falls_the_way_it_leans():
    env = CartPoleEnv("balance")
    env.state = (0.0, 0.0, 0.05, 0.0)  # leaning a little towards +x
    for _ in range(round(0.5 / env.dt)):  # 0.5 s: growth by cosh(0.5 s * 4 / s), 4 / s the
        # unstable mode's rate
        env.step(np.zeros(1, dtype=np.float32))
    assert env.state[2] > 0.1 and env.state[3] > 0


def test_state_roundtrip_and_observation_layout():
    env = cartpole(SWINGUP_ID)
    env.state = (0.5, -0.3, 1.5 * math.pi, 1.2)
    np.testing.assert_allclose(env.state, (0.5, -0.3, -0.5 * math.pi, 1.2), atol=1e-12)

    obs, _ = env.reset(seed=3)
    x, x_dot, theta, theta_dot = env.state
    expected = [x / 2.4, x_dot / 2, math.cos(theta), math.sin(theta), theta_dot / 3]
    assert obs.dtype == np.float32
    np.testing.assert_allclose(obs, expected, rtol=1e-6)
    assert abs(abs(theta) - math.pi) < 0.05  # swing-up starts hanging down


def test_observe_scales_each_quantity_and_takes_arrays_of_states():
    assert CartPoleEnv.obs_scales == (CartPoleEnv.x_threshold, 2.0, 3.0)
    one = CartPoleEnv.observe(1.2, -1.0, math.pi / 2, 6.0)
    np.testing.assert_allclose(one, [0.5, -0.5, 0.0, 1.0, 2.0], atol=1e-7)
    rows = CartPoleEnv.observe(0.0, 0.0, np.array([0.0, math.pi]), np.array([3.0, -3.0]))
    assert rows.shape == (2, 5) and rows.dtype == np.float32
    np.testing.assert_allclose(rows, [[0, 0, 1, 0, 1], [0, 0, -1, 0, -1]], atol=1e-7)


def test_control_step_is_held_for_dt_over_its_substeps():
    env = CartPoleEnv("swingup")
    assert env.dt == pytest.approx(0.04) and env.dt / env.substeps == pytest.approx(0.005)
    env.state = (0.0, 1.0, math.pi, 0.0)  # coasting, pole hanging straight down: no forces
    env.step(np.zeros(1, dtype=np.float32))
    assert env.state[0] == pytest.approx(env.dt, rel=1e-3)


def test_balance_starts_anywhere_in_the_middle_of_the_track_swingup_at_rest():
    balance, swingup = cartpole(BALANCE_ID), cartpole(SWINGUP_ID)
    starts = []
    for seed in range(200):
        balance.reset(seed=seed)
        starts.append(balance.state)
    low, high = np.min(starts, axis=0), np.max(starts, axis=0)
    spread = np.array([1.0, 0.5, 0.05, 0.05])  # x, x_dot, theta, theta_dot
    assert np.all(high <= spread) and np.all(low >= -spread)
    assert np.all(high > 0.9 * spread) and np.all(low < -0.9 * spread)  # all of it is used
    swingup.reset(seed=0)
    x, x_dot, theta, theta_dot = swingup.state
    assert max(abs(x), abs(x_dot), abs(theta_dot)) <= 0.05  # hanging down, at rest
    assert abs(abs(theta) - math.pi) <= 0.05


def rollout(env: gym.Env, seed: int, actions: np.ndarray) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, _, _ = env.step(a)
        out.append(np.append(obs, reward))
        if terminated:
            break
    return np.concatenate(out)


@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_same_seed_same_trajectory(env_id):
    actions = np.random.default_rng(0).uniform(-1, 1, size=(200, 1)).astype(np.float32)
    fresh = rollout(gym.make(env_id), 7, actions)
    used = gym.make(env_id)
    rollout(used, 1, actions[::-1])  # an earlier episode must leave nothing behind
    np.testing.assert_array_equal(rollout(used, 7, actions), fresh)
    assert not np.array_equal(rollout(used, 8, actions)[:5], fresh[:5])


# ---- cart-pole: the two tasks ------------------------------------------------------------


def test_balance_terminates_when_the_pole_falls_and_pays_nothing_for_it():
    env = gym.make(BALANCE_ID)
    env.reset(seed=0)
    cart, steps, terminated = env.unwrapped, 0, False
    while not terminated and steps < 500:
        _, reward, terminated, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
        steps += 1
        x, _, theta, _ = cart.state
        assert reward == (0.0 if terminated else cart.balance_reward(x, theta))
        assert not truncated
    assert terminated and steps < 100
    assert abs(cart.state[2]) > cart.theta_threshold


def test_balance_reward_formula():
    env = cartpole(BALANCE_ID)
    r, x_max, theta_max = env.balance_reward, env.x_threshold, env.theta_threshold
    assert r(0.0, 0.0) == 1.0  # upright in the centre
    assert r(x_max, 0.0) == r(-x_max, 0.0) == r(0.0, theta_max) == 0.5  # at either limit
    assert r(x_max, theta_max) == 0.0  # at both
    assert r(1.2, -0.1) == pytest.approx(1 - (1.2 / 2.4) ** 2 / 2 - (0.1 / theta_max) ** 2 / 2)

    env.reset(seed=0)
    _, reward, terminated, _, _ = env.step(np.array([0.3], dtype=np.float32))
    x, _, theta, _ = env.state
    assert not terminated and reward == pytest.approx(r(x, theta))


def test_balance_terminates_when_the_cart_leaves_the_track():
    env = cartpole(BALANCE_ID)
    env.reset(seed=0)
    env.state = (2.3, 1.5, 0.0, 0.0)  # coasting off the end at 0.06 m a step, pole upright
    terminations = [env.step(np.zeros(1, dtype=np.float32))[2] for _ in range(3)]
    assert terminations == [False, True, True]
    x, _, theta, _ = env.state
    assert x > env.x_threshold and abs(theta) < env.theta_threshold


def test_swingup_never_terminates_and_is_truncated_at_500():
    env = gym.make(SWINGUP_ID)
    env.reset(seed=0)
    env.action_space.seed(0)
    x_limit = env.unwrapped.x_threshold + 0.05  # the end stops (pymunk's joints give a little)
    for t in range(1, 501):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated and truncated == (t == 500)
        assert abs(obs[0]) < x_limit and -0.01 <= reward <= 1.0

    for state in [(0.0, 0.0, 0.0, 0.0), (2.4, 1.0, 0.5, 3.0), (-2.4, -1.0, -3.0, -5.0)]:
        env.unwrapped.state = state  # upright, at a track end, fallen: nothing ends it
        assert not env.unwrapped.step(np.zeros(1, dtype=np.float32))[2]


def test_swingup_track_ends_stop_the_cart():
    env = cartpole(SWINGUP_ID)
    env.reset(seed=0)
    for _ in range(150):
        env.step(np.ones(1, dtype=np.float32))  # full force, into the right-hand stop
    x, x_dot, _, _ = env.state
    assert abs(x - env.x_threshold) < 0.05 and abs(x_dot) < 0.1


def test_swingup_reward_formula():
    env = cartpole(SWINGUP_ID)
    r = env.swingup_reward
    assert r(0.0, 0.0, 0.0) == 1.0  # upright, centred, no effort
    assert r(0.0, math.pi, 0.0) == pytest.approx(0.0)  # hanging
    assert r(env.x_threshold, 0.0, 0.0) == 0.5  # upright at a track end
    assert r(0.0, math.pi / 2, 1.0) == pytest.approx(0.5 - 0.01)  # horizontal, full effort
    assert r(1.2, 1.0, -0.5) == pytest.approx(
        (1 + math.cos(1.0)) / 2 * (1 - (1.2 / 2.4) ** 2 / 2) - 0.01 * 0.25
    )

    env.reset(seed=0)
    _, reward, _, _, _ = env.step(np.array([-0.5], dtype=np.float32))
    x, _, theta, _ = env.state
    assert reward == pytest.approx(r(x, theta, -0.5))


def pole_energy(env: CartPoleEnv, theta: float, theta_dot: float) -> float:
    """The pole's energy about its hinge, 0 when at rest upright, -m g L when hanging."""
    m, L, g = env.pole_mass, env.pole_length, env.gravity
    return m * L * L / 3 * theta_dot**2 / 2 + m * g * L / 2 * (math.cos(theta) - 1)


def test_energy_pumping_swings_the_pole_up_within_an_episode():
    """Åström-Furuta energy control: push so as to raise the pole's energy towards upright's,
    and spring the cart to the centre. The pole must get above horizontal without the cart
    ever reaching an end stop, so the swing-up is possible for a learner too."""
    env = gym.make(SWINGUP_ID)
    env.reset(seed=0)
    cart, highest, widest, truncated = env.unwrapped, -1.0, 0.0, False
    while not truncated:
        x, x_dot, theta, theta_dot = cart.state
        pump = 2.0 * pole_energy(cart, theta, theta_dot) * theta_dot * math.cos(theta)
        action = np.array([pump - 1.0 * x - 1.5 * x_dot], dtype=np.float32)
        _, _, terminated, truncated, _ = env.step(action)
        assert not terminated  # not even when the pole is up
        highest = max(highest, math.cos(cart.state[2]))
        widest = max(widest, abs(cart.state[0]))
    assert highest > 0.0
    assert widest < cart.x_threshold - 0.5


# ---- cart-pole: rendering ----------------------------------------------------------------


def test_render_draws_the_pole():
    env = cartpole(SWINGUP_ID, render_mode="rgb_array")
    env.reset(seed=0)
    env.state = (0.0, 0.0, 0.0, 0.0)
    upright = env.render()
    env.state = (0.0, 0.0, math.pi, 0.0)
    hanging = env.render()
    assert upright.shape == (300, 400, 3) and upright.dtype == np.uint8
    assert len(np.unique(upright.reshape(-1, 3), axis=0)) > 3
    half_pole_up = int(150 - 0.5 * env.pole_length * 400 / (2 * (2.4 + env.pole_length)))
    white = [255, 255, 255]
    assert list(upright[half_pole_up, 200]) != white
    assert list(hanging[half_pole_up, 200]) == white
    assert list(hanging[300 - half_pole_up, 200]) != white


def test_render_without_render_mode_warns():
    env = cartpole(BALANCE_ID)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


# ---- wrappers ----------------------------------------------------------------------------


def test_discretize_action_on_pendulum():
    env = DiscretizeAction(gym.make("Pendulum-v1"), 5)
    assert env.action_space == spaces.Discrete(5)
    np.testing.assert_array_equal(env.action_values[:, 0], [-2, -1, 0, 1, 2])
    assert env.to_continuous(0)[0] == -2.0 and env.to_continuous(4)[0] == 2.0
    env.reset(seed=0)
    env.step(4)
    assert env.unwrapped.last_u == 2.0  # the torque Pendulum applied


def test_discretize_action_grid_in_several_dimensions():
    box = spaces.Box(np.array([-1.0, 0.0]), np.array([1.0, 10.0]), dtype=np.float64)
    env = DiscretizeAction(SpacesOnly(box, box), (3, 2))
    assert env.action_space == spaces.Discrete(6)
    expected = [[-1, 0], [-1, 10], [0, 0], [0, 10], [1, 0], [1, 10]]  # C order
    np.testing.assert_array_equal(env.action_values, expected)
    assert env.action_values.dtype == box.dtype


def test_discretize_action_refuses_bad_input():
    box = spaces.Box(-1.0, 1.0, shape=(1,))
    with pytest.raises(ValueError, match="at least 2 bins"):
        DiscretizeAction(SpacesOnly(box, box), 1)
    with pytest.raises(ValueError, match="one bin count or 1"):
        DiscretizeAction(SpacesOnly(box, box), (3, 3))
    with pytest.raises(TypeError, match="Box"):
        DiscretizeAction(SpacesOnly(box, spaces.Discrete(3)), 3)


@pytest.fixture
def grid_env() -> DiscretizeObservation:
    box = spaces.Box(np.array([-1.0, 0.0, 5.0]), np.array([1.0, 2.0, 6.0]), dtype=np.float64)
    return DiscretizeObservation(SpacesOnly(box, box), (3, 4, 2))


def test_discretize_observation_grid(grid_env):
    assert grid_env.grid_shape == (3, 4, 2)
    assert grid_env.observation_space == spaces.Discrete(24)
    np.testing.assert_allclose(grid_env.bin_centers[0], [-2 / 3, 0, 2 / 3])
    np.testing.assert_allclose(grid_env.bin_centers[1], [0.25, 0.75, 1.25, 1.75])
    np.testing.assert_allclose(grid_env.decode(0), [-2 / 3, 0.25, 5.25])
    inside = np.array([0.9, 0.6, 5.1])  # cell (2, 1, 0)
    assert grid_env.encode(inside) == np.ravel_multi_index((2, 1, 0), (3, 4, 2))


def test_discretize_observation_roundtrip_at_centres(grid_env):
    for index in range(24):
        centre = grid_env.decode(index)
        assert grid_env.observation_space.contains(grid_env.encode(centre))
        assert grid_env.encode(centre) == index


def test_discretize_observation_clips_to_edge_cells(grid_env):
    assert grid_env.encode([-100.0, 100.0, 5.5]) == np.ravel_multi_index((0, 3, 1), (3, 4, 2))
    assert grid_env.encode([1.0, 2.0, 6.0]) == 23  # the upper bounds are in the last cells


def test_discretize_observation_needs_finite_bounds():
    env = gym.make(BALANCE_ID)
    with pytest.raises(ValueError, match=r"dimension\(s\) \[1, 4\] have infinite bounds"):
        DiscretizeObservation(env, 5)
    finite = DiscretizeObservation(env, 5, low=-3.0, high=3.0)
    assert finite.observation_space == spaces.Discrete(5**5)


def test_pendulum_angle_observation():
    env = PendulumAngleObservation(gym.make("Pendulum-v1"))
    np.testing.assert_allclose(env.observation_space.low, [-math.pi, -8], rtol=1e-6)
    np.testing.assert_allclose(env.observation_space.high, [math.pi, 8], rtol=1e-6)
    for theta in [0.0, 1.0, -2.5, math.pi, 3 * math.pi / 2]:
        raw = np.array([math.cos(theta), math.sin(theta), 0.7], dtype=np.float32)
        obs = env.observation(raw)
        assert obs.dtype == np.float32 and obs in env.observation_space
        np.testing.assert_allclose(obs, [wrap_angle(theta), 0.7], atol=1e-6)
    assert env.observation(np.array([-1.0, 0.0, 0.0], dtype=np.float32))[0] == np.float32(
        -math.pi
    )  # the half-open interval: pi is reported as -pi

    obs, _ = env.reset(seed=0)
    theta, theta_dot = env.unwrapped.state
    np.testing.assert_allclose(obs, [wrap_angle(theta), theta_dot], atol=1e-6)


def test_angle_observation_on_the_cart_pole():
    env = AngleObservation(gym.make(SWINGUP_ID), cos_index=2)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4,) and obs in env.observation_space
    x, x_dot, theta, theta_dot = env.unwrapped.state  # as observed: x, x_dot, theta_dot scaled
    np.testing.assert_allclose(obs, [x / 2.4, x_dot / 2, theta, theta_dot / 3], atol=1e-6)


# ---- make_env ----------------------------------------------------------------------------


def test_make_env_plain_is_gymnasium_make():
    env = make_env("Pendulum-v1", render_mode="rgb_array", g=9.81)
    assert isinstance(env.action_space, spaces.Box) and env.render_mode == "rgb_array"
    assert env.unwrapped.g == 9.81


def test_make_env_pendulum_discrete_actions_and_observations():
    env = make_env("Pendulum-v1", discrete_actions=5, discrete_obs=(9, 7))
    assert env.action_space == spaces.Discrete(5)
    assert env.observation_space == spaces.Discrete(63)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(0)
    assert env.observation_space.contains(obs)
    assert env.unwrapped.last_u == -2.0
    theta, theta_dot = env.unwrapped.state
    grid = env.get_wrapper_attr("encode")
    assert obs == grid([wrap_angle(theta), theta_dot])


@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_make_env_cartpole_discrete(env_id):
    env = make_env(env_id, discrete_actions=3, discrete_obs=4)
    assert env.action_space == spaces.Discrete(3)
    assert env.observation_space == spaces.Discrete(4**4)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(2)
    assert env.observation_space.contains(obs)


def test_state_grid_and_action_values_find_the_wrappers_under_any_others():
    env = gym.wrappers.RecordEpisodeStatistics(
        make_env("Pendulum-v1", discrete_actions=3, discrete_obs=(5, 4))
    )
    grid = ddpg_core.envs.state_grid(env)
    assert grid.grid_shape == (5, 4) and len(grid.bin_centers) == 2
    assert np.allclose(grid.decode(0), [c[0] for c in grid.bin_centers])
    assert ddpg_core.envs.action_values(env)[:, 0].tolist() == [-2.0, 0.0, 2.0]
    with pytest.raises(ValueError, match="no discrete observations"):
        ddpg_core.envs.state_grid(make_env("Pendulum-v1", discrete_actions=3))


@pytest.mark.parametrize("actions", ["random", "fixed"])
def test_pendulum_arrays_step_as_gymnasiums_pendulum_for_whole_episodes(actions):
    """Three pendulums for ten episodes (so through nine resets), each beside the
    gymnasium env a single Trainer with that seed would step; actions beyond the torque
    limit too, which both clip: the same observations, rewards and flags, to the bit."""
    seeds = (0, 7, 123)
    singles = [gym.make("Pendulum-v1") for _ in seeds]
    obs = np.stack([env.reset(seed=s)[0] for env, s in zip(singles, seeds, strict=True)])
    arrays = PendulumArrays(seeds)
    np.testing.assert_array_equal(arrays.reset(), obs)
    rng = np.random.default_rng(1)
    for t in range(2_000):
        if actions == "random":
            a = rng.uniform(-2.5, 2.5, (3, 1)).astype(np.float32)
        else:
            a = np.full((3, 1), 1.5 if t % 50 < 25 else -3.0, np.float32)
        next_obs, reward, terminated, truncated = arrays.step(a)
        want = [env.step(a[k]) for k, env in enumerate(singles)]
        np.testing.assert_array_equal(next_obs, np.stack([w[0] for w in want]), err_msg=str(t))
        np.testing.assert_array_equal(reward, [w[1] for w in want], err_msg=str(t))
        assert terminated.tolist() == [w[2] for w in want] == [False] * 3
        assert truncated.tolist() == [w[3] for w in want] == [(t + 1) % 200 == 0] * 3
        if truncated.any():
            obs = np.stack([env.reset()[0] for env in singles])  # each env's stream goes on
            np.testing.assert_array_equal(arrays.reset_done(truncated), obs)


def test_make_vec_of_the_package_pendulum_steps_as_gymnasiums_sync_vector_env():
    """gymnasium's conventions: seeds s + i, next-step autoreset, the same numbers."""
    ours = gym.make_vec(PENDULUM_VECTOR_ID, num_envs=3)
    sync = gym.make_vec("Pendulum-v1", num_envs=3, vectorization_mode="sync")
    assert isinstance(ours, PendulumVectorEnv) and ours.action_space == sync.action_space
    assert ours.observation_space == sync.observation_space
    for seed in (5, None):  # a seeded reset, then one that goes on with each env's stream
        np.testing.assert_array_equal(ours.reset(seed=seed)[0], sync.reset(seed=seed)[0])
        rng = np.random.default_rng(2)
        for t in range(450):  # through two time limits and their autoresets
            a = rng.uniform(-2.5, 2.5, (3, 1)).astype(np.float32)
            for got, want in zip(ours.step(a)[:4], sync.step(a)[:4], strict=True):
                np.testing.assert_array_equal(got, want, err_msg=str(t))
    assert solve_threshold(PENDULUM_VECTOR_ID) == solve_threshold("Pendulum-v1") == -200.0
    for bad in (dict(seed=[1, 2]), dict(seed=[1, None, 3]), dict(options={"reset_mask": 1})):
        with pytest.raises(ValueError, match=r"seed per env|no options"):
            ours.reset(**bad)
