"""How a run is judged: greedy episodes from fixed starts, discounted returns, and "solved".

An evaluation plays one deterministic episode (no exploration noise) per evaluation
environment, each reset to its own fixed seed, so every evaluation of every run starts
from the same states. A run counts as **solved** at its first evaluation whose mean
return reaches the environment's threshold: -200 on Pendulum-v1 (this course's
convention: gymnasium gives Pendulum no ``reward_threshold``), else the threshold
registered in the environment's spec.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from ddpg_core.envs.vector import as_vector

if TYPE_CHECKING:
    from ddpg_core.agents.base import Agent

SOLVE_THRESHOLDS = {"Pendulum-v1": -200.0}  # Pendulum has no reward_threshold in its spec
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
    traces, cuts = _play_greedy(agent, envs, watch)
    returns = [sum(r for *_, r in t) for t in traces]
    states = np.stack([s for t in traces for s, _, _ in t])
    actions = np.stack([a for t in traces for _, a, _ in t])
    q_pred = float(np.mean(agent.q_values(states, actions)))
    tails = _greedy_values(agent, cuts)
    to_go = [
        discounted_returns([r for *_, r in t], gamma, v) for t, v in zip(traces, tails, strict=True)
    ]
    return returns, q_pred, float(np.mean(np.concatenate(to_go)))


def _play_greedy(
    agent: Agent, envs: list[gym.Env], watch: list | None = None
) -> tuple[list[list], list]:
    """Every env's episode as (s_t, a_t, r_t) triples, and the state where a time limit cut
    it (None where it terminated). The envs step in lockstep, as one (``envs.vector``: the
    pendulums as arrays): one batched act and one step of the envs still playing."""
    vector = as_vector(envs, [EVAL_SEED + i for i in range(len(envs))])
    obs = vector.reset()
    if watch is not None:
        watch.append(vector.physical_state(0))
    traces: list[list[tuple[Any, Any, float]]] = [[] for _ in envs]
    cuts: list[Any] = [None] * len(envs)
    active = np.arange(len(envs))
    while active.size:
        actions = agent.act_batch(obs[active])
        next_obs, rewards, terminated, truncated = vector.step(actions, active)
        for j, i in enumerate(active):
            traces[i].append((obs[i], actions[j], float(rewards[j])))
            if truncated[j] and not terminated[j]:
                cuts[i] = next_obs[j]
        obs = obs.copy()
        obs[active] = next_obs
        if watch is not None and active[0] == 0:
            watch.append(vector.physical_state(0))
        active = active[~(terminated | truncated)]
    return traces, cuts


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
    returns, q_pred, mc = run_greedy_episodes(agent, envs, gamma, watch)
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
