"""How a run is judged: greedy episodes from fixed starts, discounted returns, and "solved".

An evaluation plays one deterministic episode (no exploration noise) per evaluation
environment, each reset to its own fixed seed, so every evaluation of every run starts
from the same states. A run counts as **solved** at its first evaluation whose mean
return reaches the environment's threshold: -200 on Pendulum-v1 (this course's
convention: gymnasium gives Pendulum no ``reward_threshold``), else the threshold
registered in the environment's spec.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from ddpg_core.envs.vector import PENDULUM_IDS, as_vector

if TYPE_CHECKING:
    from ddpg_core.agents.base import Agent

# Pendulum has no reward_threshold in its spec
SOLVE_THRESHOLDS = dict.fromkeys(PENDULUM_IDS, -200.0)
EVAL_SEED = 10_000  # evaluation episode i starts from reset(seed=EVAL_SEED + i)


def solve_threshold(env_id: str) -> float | None:
    """The eval return that counts as solved: -200 on Pendulum-v1, else the spec's threshold."""
    if env_id in SOLVE_THRESHOLDS:
        return SOLVE_THRESHOLDS[env_id]
    return gym.spec(env_id).reward_threshold


def first_solved(evals: Sequence[dict], env_id: str) -> dict | None:
    """The first evaluation whose mean return reached the env's threshold, or None."""
    threshold = solve_threshold(env_id)
    return None if threshold is None else first_reaching(evals, threshold)


def first_reaching(evals: Sequence[dict], line: float) -> dict | None:
    """The first evaluation whose mean return reached ``line``, or None."""
    return next((e for e in evals if e["return_mean"] >= line), None)


def run_greedy_episodes(
    agent: Agent, envs: list[gym.Env], gamma: float, watch: list | None = None
) -> tuple[list[float], float, float]:
    """One deterministic episode per env, each reset to seed ``EVAL_SEED + i``.

    Returns the undiscounted returns, the mean predicted Q(s_t, a_t) over every visited
    step, and the mean discounted return-to-go G_t over the same steps (see
    ``discounted_returns``: where a time limit cut an episode, G_t bootstraps from the
    critic's value of the last state, as the critic's own target does). ``watch``, a list,
    receives the physical state of the first env's episode at every step (for a replay).
    """
    rollout = GreedyRollout(lambda obs, rows: agent.act_batch(obs[rows]), envs, watch=watch)
    while not rollout.done:
        rollout.step()
    return summarise(agent, rollout.traces, rollout.cuts, gamma)


class GreedyRollout:
    """Greedy episodes from the evaluation starts, one per env, all envs stepped in
    lockstep as one (``envs.vector``: the pendulums as arrays), a time step per ``step()``,
    so that a job can stop between two steps (at its deadline) and go on.

    ``act(obs, rows)`` gives the greedy actions of the envs ``rows`` (those still playing)
    from every env's observation ``obs``: one agent's batched act, or the batched engine's
    for several agents at once (``starts`` = E: env i of the j-th agent evaluated at row
    j E + i). Env i of each agent starts from ``EVAL_SEED + i``. When ``done``,
    ``traces[i]`` holds env i's episode as (s_t, a_t, r_t) and ``cuts[i]`` the state where a
    time limit cut it (None where it terminated). ``watch``: as ``run_greedy_episodes``.
    """

    def __init__(
        self, act: Callable[[np.ndarray, np.ndarray], np.ndarray], envs: Sequence[gym.Env],
        starts: int | None = None, watch: list | None = None,
    ) -> None:  # fmt: skip
        starts = starts or len(envs)
        self.vector = as_vector(envs, [EVAL_SEED + i % starts for i in range(len(envs))])
        self.act, self.watch = act, watch
        self.obs = self.vector.reset()
        self.traces: list[list[tuple[Any, Any, float]]] = [[] for _ in envs]
        self.cuts: list[Any] = [None] * len(envs)
        self.active = np.arange(len(envs))
        if watch is not None:
            watch.append(self.vector.physical_state(0))

    @property
    def done(self) -> bool:
        return not self.active.size

    def step(self) -> None:
        """One greedy action and one env step of every env still playing."""
        active = self.active
        actions = self.act(self.obs, active)
        next_obs, rewards, terminated, truncated = self.vector.step(actions, active)
        for j, i in enumerate(active):
            self.traces[i].append((self.obs[i], actions[j], float(rewards[j])))
            if truncated[j] and not terminated[j]:
                self.cuts[i] = next_obs[j]
        self.obs = self.obs.copy()
        self.obs[active] = next_obs
        if self.watch is not None and active[0] == 0:
            self.watch.append(self.vector.physical_state(0))
        self.active = active[~(terminated | truncated)]


def summarise(
    agent: Agent, traces: list[list], cuts: list, gamma: float
) -> tuple[list[float], float, float]:
    """``run_greedy_episodes``' three results from one agent's finished episodes."""
    returns = [sum(r for *_, r in t) for t in traces]
    states = np.stack([s for t in traces for s, _, _ in t])
    actions = np.stack([a for t in traces for _, a, _ in t])
    q_pred = float(np.mean(agent.q_values(states, actions)))
    tails = _greedy_values(agent, cuts)
    to_go = [
        discounted_returns([r for *_, r in t], gamma, v) for t, v in zip(traces, tails, strict=True)
    ]
    return returns, q_pred, float(np.mean(np.concatenate(to_go)))


def _greedy_values(agent: Agent, states: list[Any]) -> list[float]:
    """Q(s, greedy action) for each state, 0.0 for None (an episode that terminated)."""
    known = [s for s in states if s is not None]
    if not known:
        return [0.0] * len(states)
    batch = np.stack(known)
    values = iter(agent.q_values(batch, agent.act_batch(batch)).tolist())
    return [0.0 if s is None else next(values) for s in states]


def evaluate(
    agent: Agent, envs: list[gym.Env], gamma: float, step: int, watch: list | None = None
) -> dict[str, float]:
    """One evaluation row: mean and spread of the greedy returns, the critic against them
    (``watch``: as ``run_greedy_episodes``)."""
    return row(step, *run_greedy_episodes(agent, envs, gamma, watch))


def row(step: int, returns: list[float], q_pred: float, mc: float) -> dict[str, float]:
    """An evaluation row of the History from ``run_greedy_episodes``' results at ``step``."""
    return {
        "step": step,
        "return_mean": float(np.mean(returns)),
        "return_std": float(np.std(returns)),
        "q_pred": q_pred,
        "mc_return": mc,
    }


def discounted_returns(rewards: list[float], gamma: float, tail: float = 0.0) -> np.ndarray:
    """G_t = r_t + gamma r_{t+1} + ... + gamma^(T-t) * tail, computed backwards.

    ``tail`` is the value of the state where the episode stopped: 0 when it terminated;
    when a time limit cut it, the critic's own Q(s_T, mu(s_T)). The task goes on past the
    cut and the critic (rightly) bootstraps through it, so a return cut at T would sit
    below a perfect critic over the last ~1/(1 - gamma) steps, by up to gamma^(T-t) |V(s_T)|.
    """
    out, g = np.empty(len(rewards)), tail
    for t in range(len(rewards) - 1, -1, -1):
        g = rewards[t] + gamma * g
        out[t] = g
    return out
