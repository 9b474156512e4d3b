"""Time to solve Pendulum-v1: this project's DDPG against Stable-Baselines3's, same machine.

    python bench/time_to_solve.py                  # 5 seeds of ours, 1 of the peer
    python bench/time_to_solve.py --peer-seeds 0 1 # more peer seeds
    python bench/time_to_solve.py --no-peer        # ours only
    python bench/time_to_solve.py --no-peer --set tau=0.01   # ours with a changed preset

Both learners are timed the same way: every 500 env steps the 10-episode
greedy evaluation of ddpg_core.trainer.run_greedy_episodes (fixed seeds) runs,
and the clock (evaluation included) stops at the first mean return >= -200.
The peer uses the rl-baselines3-zoo Pendulum-v1 DDPG settings. Both run with
one torch thread.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from bench.peers import PeerAgent
from ddpg_core.agents import get_algo
from ddpg_core.config import parse_overrides
from ddpg_core.evaluation import run_greedy_episodes, solve_threshold
from ddpg_core.nets import set_torch_threads
from ddpg_core.trainer import Trainer

ENV_ID = "Pendulum-v1"
EVAL_EVERY, EVAL_EPISODES = 500, 10
THRESHOLD = solve_threshold(ENV_ID)


def ours(seed: int, max_steps: int, changes: dict) -> tuple[int | None, float]:
    """(env steps, wall seconds) until solved with the fast preset; (None, s) if never."""
    config = get_algo("ddpg").config("fast", **changes)
    trainer = Trainer(
        "ddpg", config, ENV_ID, seed, eval_every=EVAL_EVERY, eval_episodes=EVAL_EPISODES
    )
    trainer.train(max_steps, until_return=THRESHOLD)
    solved = trainer.solved_eval()
    return (solved["step"], solved["wall_s"]) if solved else (None, trainer.wall_s)


def peer(seed: int, max_steps: int = 20_000) -> tuple[int | None, float]:
    """SB3 DDPG with rl-baselines3-zoo's hyperparameters for Pendulum-v1."""
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    eval_envs = [gym.make(ENV_ID) for _ in range(EVAL_EPISODES)]
    result: dict[str, float | int | None] = {"step": None}

    class SolveClock(BaseCallback):
        def _on_training_start(self) -> None:
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            if self.num_timesteps % EVAL_EVERY:
                return True
            returns, _, _ = run_greedy_episodes(PeerAgent(self.model), eval_envs, 0.98)
            result["wall_s"] = time.perf_counter() - self.start
            if np.mean(returns) >= THRESHOLD:
                result["step"] = self.num_timesteps
                return False  # solved: stop the clock here, as for ours
            return True

    model = DDPG(
        "MlpPolicy",
        ENV_ID,
        gamma=0.98,
        buffer_size=200_000,
        learning_starts=10_000,
        action_noise=NormalActionNoise(np.zeros(1), 0.1 * np.ones(1)),
        learning_rate=1e-3,
        policy_kwargs={"net_arch": [400, 300]},
        seed=seed,
        device="cpu",
    )
    model.learn(total_timesteps=max_steps, callback=SolveClock())
    return result["step"], float(result["wall_s"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--peer-seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--no-peer", action="store_true")
    parser.add_argument("--max-steps", type=int, default=20_000)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    args = parser.parse_args()
    set_torch_threads(1)
    changes = parse_overrides(get_algo("ddpg").config_cls, args.overrides)
    mine = [report("ddpg_core fast", s, *ours(s, args.max_steps, changes)) for s in args.seeds]
    print(f"ddpg_core median: {median_of(mine, 0)} steps, {median_of(mine, 1):.1f} s")
    if args.no_peer:
        return
    theirs = [report("SB3 zoo", s, *peer(s, args.max_steps)) for s in args.peer_seeds]
    print(f"SB3 median: {median_of(theirs, 0)} steps, {median_of(theirs, 1):.1f} s")
    ratio = median_of(mine, 1) / median_of(theirs, 1)
    print(f"ratio of median time-to-solve (ours / SB3): {ratio:.3f} (1/{1 / ratio:.1f})")


def report(name: str, seed: int, steps: int | None, wall_s: float) -> tuple[float, float]:
    shown = steps if steps is not None else "not solved"
    print(f"{name} seed {seed}: solved at {shown} steps, {wall_s:.1f} s", flush=True)
    return (steps if steps is not None else float("inf")), (
        wall_s if steps is not None else float("inf")
    )


def median_of(rows: list[tuple[float, float]], i: int) -> float:
    return statistics.median(r[i] for r in rows)


if __name__ == "__main__":
    main()
