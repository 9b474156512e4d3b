"""Why is `ddpg_core/CartPoleBalance-v0` hard? Three cart-poles side by side (issue 17).

    python bench/cartpole_probe.py              # 20 seeded episodes per figure
    python bench/cartpole_probe.py --seeds 5

For `ddpg_core/CartPoleBalance-v0`, Gymnasium's `CartPole-v1` and MuJoCo's
`InvertedPendulum-v5`, it prints:

- the physics and scales read from each env: time per step (and physics substeps), the
  action and how it maps to a force, masses and lengths, observation and termination bounds,
  episode length and reward per step;
- how long a uniformly random policy survives (mean and min-max over the seeded episodes);
- a hand-written linear state feedback, force = kp*theta + kd*theta_dot + kx*x + kv*x_dot
  (a PD on the pole angle plus a small PD on the cart; CartPole-v1 pushes by its sign):
  the mean return from the env's own resets, and which larger start angles (set after reset,
  everything else zero) it still balances for a whole episode.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import ddpg_core  # noqa: F401  (registers ddpg_core/CartPoleBalance-v0)

State = tuple[float, float, float, float]  # (x, x_dot, theta, theta_dot), theta + leans to +x
START_ANGLES_DEG = (2, 4, 6, 8, 10, 11)  # all inside every env's termination angle


@dataclass(frozen=True)
class Probe:
    """One env: how to read its state, turn a force into its action, and place its state."""

    env_id: str
    gains: tuple[float, float, float, float]  # kp, kd, kx, kv, in N per rad, rad/s, m, m/s
    read: Callable[[gym.Env], State]
    act: Callable[[gym.Env, float], object]  # force in newtons -> the env's action
    place: Callable[[gym.Env, State], None]  # set the simulator's state after reset


def _balance_read(env: gym.Env) -> State:
    return tuple(env.unwrapped.state)


def _balance_place(env: gym.Env, s: State) -> None:
    env.unwrapped.state = s


def _balance_act(env: gym.Env, force: float) -> np.ndarray:
    return np.array([np.clip(force / env.unwrapped.force_mag, -1.0, 1.0)], dtype=np.float32)


def _gym_read(env: gym.Env) -> State:
    return tuple(float(v) for v in env.unwrapped.state)


def _gym_place(env: gym.Env, s: State) -> None:
    env.unwrapped.state = np.array(s, dtype=np.float64)


def _gym_act(env: gym.Env, force: float) -> int:
    return int(force > 0)  # 1 pushes +x with force_mag, 0 pushes -x


def _mujoco_read(env: gym.Env) -> State:
    qpos, qvel = env.unwrapped.data.qpos, env.unwrapped.data.qvel
    return float(qpos[0]), float(qvel[0]), float(qpos[1]), float(qvel[1])


def _mujoco_place(env: gym.Env, s: State) -> None:
    x, x_dot, theta, theta_dot = s
    env.unwrapped.set_state(np.array([x, theta]), np.array([x_dot, theta_dot]))


def _mujoco_act(env: gym.Env, force: float) -> np.ndarray:
    gear = env.unwrapped.model.actuator_gear[0, 0]
    low, high = env.action_space.low, env.action_space.high
    return np.clip(np.array([force / gear], dtype=np.float32), low, high)


PROBES = (
    Probe("ddpg_core/CartPoleBalance-v0", (40.0, 8.0, 1.0, 3.0), _balance_read, _balance_act,
          _balance_place),
    Probe("CartPole-v1", (40.0, 8.0, 1.0, 3.0), _gym_read, _gym_act, _gym_place),
    Probe("InvertedPendulum-v5", (400.0, 60.0, 10.0, 30.0), _mujoco_read, _mujoco_act,
          _mujoco_place),
)  # fmt: skip


def physics(env: gym.Env) -> dict[str, str]:
    """The scales each env exposes, as printable strings."""
    u, spec = env.unwrapped, env.spec
    obs = env.observation_space
    rows = {"max episode steps": str(spec.max_episode_steps)}
    if spec.id.startswith("ddpg_core/"):
        rows |= {
            "time per step": f"{u.dt} s, {u.substeps} pymunk substeps",
            "action -> force": f"Box[-1,1] x {u.force_mag:g} N (clipped)",
            "masses": f"cart {u.cart_mass} kg, pole {u.pole_mass} kg (rod)",
            "pole length": f"{u.pole_length} m (pivot to tip)",
            "observation": "x/{:g}, x_dot/{:g}, cos th, sin th, th_dot/{:g}".format(*u.obs_scales),
            "termination": f"|th|>{math.degrees(u.theta_threshold):.1f} deg, |x|>{u.x_threshold}",
            "reward per step": f"1 - (x/{u.x_threshold:g})^2/2 - (th/"
            f"{math.degrees(u.theta_threshold):g} deg)^2/2, 0 on the terminating step",
            "max force / total mass": f"{u.force_mag / (u.cart_mass + u.pole_mass):.1f} m/s^2",
            "angle signal before termination": f"cos th {math.cos(u.theta_threshold):.3f}..1, "
            f"sin th +-{math.sin(u.theta_threshold):.3f}",
        }
    elif spec.id == "CartPole-v1":
        rows |= {
            "time per step": f"{u.tau} s, {u.kinematics_integrator} (no substeps)",
            "action -> force": f"Discrete(2): -/+ {u.force_mag:g} N",
            "masses": f"cart {u.masscart} kg, pole {u.masspole} kg",
            "pole length": f"{2 * u.length} m (half-length {u.length})",
            "observation": "x, x_dot, th, th_dot",
            "termination": f"|th|>{math.degrees(u.theta_threshold_radians):.1f} deg, "
            f"|x|>{u.x_threshold}",
            "reward per step": "+1 (also on the terminating step)",
            "max force / total mass": f"{u.force_mag / u.total_mass:.1f} m/s^2",
            "angle signal before termination": f"th +-{u.theta_threshold_radians:.3f} rad",
        }
    else:  # InvertedPendulum-v5
        m = u.model
        gear, (lo, hi) = m.actuator_gear[0, 0], m.actuator_ctrlrange[0]
        pole = m.geom("cpole")
        rows |= {
            "time per step": f"{u.dt:g} s, {u.frame_skip} MuJoCo steps of {m.opt.timestep:g} s",
            "action -> force": f"Box[{lo:g},{hi:g}] x gear {gear:g} = +-{hi * gear:g} N",
            "masses": f"cart {m.body('cart').mass[0]:.2f} kg, pole {m.body('pole').mass[0]:.2f} kg",
            "pole length": f"{2 * pole.size[1]:.2f} m (capsule), joint damping "
            f"{m.dof_damping[0]:g}",
            "observation": "x, th, x_dot, th_dot",
            "termination": f"|th|>0.2 rad = 11.5 deg; x limited to "
            f"{m.jnt_range[0][0]:g}..{m.jnt_range[0][1]:g} m by the joint",
            "reward per step": "+1, 0 on the terminating step",
            "max force / total mass": f"{hi * gear / m.body_mass.sum():.1f} m/s^2",
            "angle signal before termination": "th +-0.200 rad",
        }
    rows["observation bounds"] = (
        "[" + ", ".join(f"{h:.3g}" for h in obs.high) + "]" if np.isfinite(obs.high).any() else
        "all +-inf"
    )  # fmt: skip
    if spec.id.startswith("ddpg_core/"):
        x, v, th, _ = u.start_spread  # theta_dot's is theta's
        rows["reset distribution"] = f"x ~ U(+-{x:g}), x_dot ~ U(+-{v:g}), th, th_dot ~ U(+-{th:g})"
    else:
        noise = getattr(u, "_reset_noise_scale", 0.05)  # CartPole-v1: U(-0.05, 0.05)
        rows["reset distribution"] = f"x, x_dot, th, th_dot ~ U(-{noise:g}, {noise:g})"
    return rows


def random_survival(env_id: str, seeds: int) -> list[int]:
    """Steps survived by uniformly random actions, one episode per seed."""
    env, lengths = gym.make(env_id), []
    for seed in range(seeds):
        env.reset(seed=seed)
        env.action_space.seed(seed)
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            steps, done = steps + 1, terminated or truncated
        lengths.append(steps)
    return lengths


def controlled_return(probe: Probe, env: gym.Env, start: State | None) -> tuple[float, bool]:
    """Return of one episode under the linear feedback, and whether it lasted the whole
    episode (was not terminated); `start` overrides the reset state."""
    if start is not None:
        probe.place(env, start)
    kp, kd, kx, kv = probe.gains
    total, terminated, truncated = 0.0, False, False
    while not (terminated or truncated):
        x, x_dot, theta, theta_dot = probe.read(env)
        force = kp * theta + kd * theta_dot + kx * x + kv * x_dot
        _, reward, terminated, truncated, _ = env.step(probe.act(env, force))
        total += float(reward)
    return total, not terminated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="episodes per figure (seeds 0..n-1)")
    args = parser.parse_args()
    started = time.process_time()

    results: dict[str, dict[str, str]] = {}
    for probe in PROBES:
        env = gym.make(probe.env_id)
        rows = physics(env)
        lengths = random_survival(probe.env_id, args.seeds)
        rows["random policy: steps"] = f"{np.mean(lengths):.1f} ({min(lengths)}-{max(lengths)})"
        kp, kd, kx, kv = probe.gains
        rows["feedback gains kp kd kx kv"] = f"{kp:g} {kd:g} {kx:g} {kv:g}"
        returns = []
        for seed in range(args.seeds):
            env.reset(seed=seed)
            returns.append(controlled_return(probe, env, None)[0])
        rows["feedback: mean return"] = (
            f"{np.mean(returns):.1f} ({min(returns):g}-{max(returns):g})"
        )
        held = []
        for deg in START_ANGLES_DEG:
            env.reset(seed=0)
            ret, lasted = controlled_return(probe, env, (0.0, 0.0, math.radians(deg), 0.0))
            held.append(f"{deg}:{'ok' if lasted else int(ret)}")
        rows["feedback from start angle (deg)"] = " ".join(held)
        results[probe.env_id] = rows
        env.close()

    names = list(results)
    labels = list(results[names[0]])
    width = max(len(label) for label in labels)
    print(f"{'':<{width}} | " + " | ".join(names))
    for label in labels:
        print(f"{label:<{width}} | " + " | ".join(results[n].get(label, "-") for n in names))
    cpu = time.process_time() - started
    print(f"\nseeds 0..{args.seeds - 1}; start-angle runs: x = x_dot = theta_dot = 0 after reset,")
    print(f"'ok' = balanced the whole episode, else the return reached; CPU {cpu:.1f} s")


if __name__ == "__main__":
    main()
