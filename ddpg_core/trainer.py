"""One step-wise trainer for every agent: acting, storing, learning, evaluating, logging.

``Trainer.run(steps=...)`` or ``run(budget_s=...)`` does a bounded chunk of
environment steps (each followed by the agent's updates) and returns, so the
same object serves the tests (a few hundred steps) and the app (a chunk per
turn of its worker). ``Trainer.train(steps, until_return=...)`` is the one loop
that trains until a number of steps, a divergence or a solve. Knobs that may change during
a run are handed over with ``set_config`` and applied when the next chunk
starts. A run whose losses or value estimates stop being finite numbers (or
grow far beyond what the rewards allow) is stopped and marked ``diverged``
with a reason, instead of raising.

The trainer knows agents only through ``agents.base.Agent``; how a run is judged
(greedy episodes, "solved") lives in ``evaluation``; what a page watches (the states of
its episodes, the agent at its evaluations) are the instruments it registers, called at
the hooks of ``ddpg_core.callbacks``; an instrument may also wrap the update it watches
(``instruments.update.UpdateTracer`` records one update's numbers, when its page asks).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np

from ddpg_core.agents import get_algo
from ddpg_core.agents.base import Agent, AgentConfig
from ddpg_core.buffers import ReplayBuffer
from ddpg_core.callbacks import Callback
from ddpg_core.config import ConfigError, structural_changes
from ddpg_core.divergence import problem, q_limit
from ddpg_core.envs import make_env
from ddpg_core.evaluation import evaluate, first_reaching, first_solved

C = TypeVar("C", bound=Callback)


@dataclass
class History:
    """Everything a run produced, as plain lists (JSON-ready, comparable with ==)."""

    episodes: list[dict] = field(default_factory=list)  # {step, return, length}
    evals: list[dict] = field(
        default_factory=list
    )  # {step, return_mean, return_std, wall_s, q_pred, mc_return}
    metrics: dict[str, list] = field(default_factory=dict)  # logged every log_every steps
    status: str = "running"  # "running" or "diverged"
    reason: str = ""

    def log(self, row: dict[str, float | None]) -> None:
        for key, value in row.items():
            self.metrics.setdefault(key, []).append(value)

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "evals": self.evals,
            "metrics": self.metrics,
            "status": self.status,
            "reason": self.reason,
        }


def replay_buffer(config: AgentConfig, env: gym.Env, seed: int) -> ReplayBuffer:
    """Algorithm 1: "Initialize replay buffer R" (without replay: room for the last step)."""
    capacity = config.buffer_size if config.replay else 1
    return ReplayBuffer.for_env(env, capacity, seed)


def recipe(algo: str, env_id: str, seed: int = 0, **options: Any) -> Callable[..., Trainer]:
    """``build(config)``: a Trainer with these arguments for any config. It pickles, so a
    worker process can build the trainer (``ddpg_core.serve.pool``); ``options`` as Trainer's."""
    return partial(Trainer, algo, env_id=env_id, seed=seed, **options)


class RunState:
    """What a Trainer and a page's view of it (``ddpg_core.serve.snapshot.TrainerView``)
    both are: an agent with its config, its History, the instruments its page registered."""

    agent: Agent
    config: AgentConfig
    env_id: str
    history: History
    callbacks: list[Callback]

    def callback(self, kind: type[C]) -> C | None:
        """This run's instrument of ``kind`` (None if its page did not register one)."""
        return next((c for c in self.callbacks if isinstance(c, kind)), None)

    @property
    def diverged(self) -> bool:
        return self.history.status == "diverged"

    def solved_eval(self) -> dict | None:
        """The first evaluation that counts as solved (``evaluation.first_solved``), or None."""
        return first_solved(self.history.evals, self.env_id)

    def configure(self, config: AgentConfig) -> None:
        """Apply new live knobs now (a Trainer's between chunks: ``set_config`` hands them over)."""
        if config != self.config:
            self.agent.configure(config)
            self.config = config


class Trainer(RunState):
    """Runs one agent on one environment; owns env, buffer, agent and History."""

    def __init__(
        self,
        algo: str,
        config: AgentConfig,
        env_id: str,
        seed: int = 0,
        *,
        eval_every: int = 500,
        eval_episodes: int = 10,
        log_every: int = 100,
        callbacks: Sequence[type[Callback]] = (),
    ) -> None:
        self.algo = get_algo(algo)
        if not isinstance(config, self.algo.config_cls):
            raise ConfigError(f"{algo} needs a {self.algo.config_cls.__name__}")
        if eval_every < 1 or eval_episodes < 1 or log_every < 1:
            raise ConfigError("eval_every, eval_episodes and log_every must be at least 1")
        self.config: AgentConfig = config
        self._pending: AgentConfig | None = None
        self.env_id, self.seed = env_id, seed
        self.eval_every, self.eval_episodes, self.log_every = eval_every, eval_episodes, log_every
        agent_seed, env_seed, buffer_seed, warmup_seed = np.random.SeedSequence(
            seed
        ).generate_state(4)
        options = self.algo.env_options(config)
        self.env = make_env(env_id, **options)
        self.eval_envs = [make_env(env_id, **options) for _ in range(eval_episodes)]
        self.agent: Agent = self.algo.agent_cls(
            config, self.env.observation_space, self.env.action_space, int(agent_seed)
        )
        self.env.action_space.seed(int(warmup_seed))
        self.buffer = replay_buffer(config, self.env, int(buffer_seed))
        self.history = History()
        self.steps, self.wall_s, self._chunk_start = 0, 0.0, None
        self.updates = 0  # learning steps (agent.update calls) so far
        self.max_abs_reward = 1.0
        self._window: dict[str, list[float]] = {}
        # the instruments a page draws (``ddpg_core.callbacks``), each this trainer's own
        self.callback_kinds = tuple(callbacks)
        self.callbacks: list[Callback] = [kind() for kind in callbacks]
        self._start_episode(seed=int(env_seed))

    # ---------------------------------------------------------------- control
    @property
    def next_config(self) -> AgentConfig:
        """The knobs the next chunk trains with: those handed over, else the current."""
        return self.config if self._pending is None else self._pending

    def set_config(self, config: AgentConfig) -> None:
        """Hand over new live knobs; they apply when the next chunk starts."""
        changed = structural_changes(self.config, config)
        if changed:
            raise ConfigError(f"changing {', '.join(changed)} needs a new run (reset)")
        self._pending = config

    def run(self, steps: int | None = None, budget_s: float | None = None) -> int:
        """Do up to ``steps`` env steps, or what fits in ``budget_s`` seconds; return how many."""
        if steps is None and budget_s is None:
            raise ValueError("run() needs steps or budget_s")
        self._take_pending()
        self._chunk_start, done = time.perf_counter(), 0
        deadline = self._chunk_start + budget_s if budget_s is not None else math.inf
        try:
            while not self.diverged and (steps is None or done < steps):
                self._step()
                done += 1
                if time.perf_counter() >= deadline:
                    break
        finally:
            self.wall_s, self._chunk_start = self.elapsed_s(), None
        return done

    def train(
        self, steps: int, *, until_return: float | None = None, budget_s: float | None = None
    ) -> bool:
        """Train until ``steps`` env steps in all, a divergence, or (with ``until_return``) an
        evaluation whose mean return reaches ``until_return``; with ``budget_s``, return after
        about that many seconds (one env step at least). Whether the run has finished.

        The one "train until N steps or solved" loop of a single agent: the command line,
        the guided experiments' single runs (``arms.ArmRun``), Compare's single agents, the
        benches and the learning tests call it (a batch of agents has ``arms.ArmBatch``).
        Chunks end at each evaluation, so a run stops at the evaluation that reached the line.
        """
        deadline = math.inf if budget_s is None else time.perf_counter() + budget_s
        while not self.finished(steps, until_return):
            to_eval = self.eval_every - self.steps % self.eval_every
            left = None if budget_s is None else max(0.0, deadline - time.perf_counter())
            self.run(steps=min(to_eval, steps - self.steps), budget_s=left)  # one step at least
            if time.perf_counter() >= deadline:
                break
        return self.finished(steps, until_return)

    def finished(self, steps: int, until_return: float | None = None) -> bool:
        """Whether ``train(steps, until_return=...)`` has nothing left to do."""
        line = until_return
        reached = line is not None and first_reaching(self.history.evals, line) is not None
        return self.steps >= steps or self.diverged or reached

    def _take_pending(self) -> None:
        """Apply the knobs handed over by ``set_config`` since the last chunk."""
        if self._pending is not None:
            self.configure(self._pending)
            self._pending = None

    def learn_once(self) -> None:
        """One learning step on a fresh minibatch, with no env step (the lessons' "Do one
        update"); ConfigError when there is nothing to learn from."""
        if len(self.buffer) == 0 or self.diverged:
            raise ConfigError("there is no transition to learn from yet: Step first")
        self._take_pending()  # a knob moved while paused applies to this update
        self._update(self._minibatch())

    def elapsed_s(self) -> float:
        """Seconds spent inside run() so far (pauses between chunks do not count)."""
        if self._chunk_start is None:
            return self.wall_s
        return self.wall_s + time.perf_counter() - self._chunk_start

    # ------------------------------------------------------------------- core
    def _start_episode(self, seed: int | None = None) -> None:
        """Algorithm 1: "Receive initial observation state s_1" (and a fresh noise process)."""
        self.obs, _ = self.env.reset(seed=seed)
        self.agent.start_episode()
        self.ep_return, self.ep_len = 0.0, 0

    def _step(self) -> None:
        """One time step of Algorithm 1's inner loop: act, execute, store, then learn."""
        warming_up = self.steps < self.config.learning_starts
        action = self._behaviour_action(warming_up)
        # Algorithm 1: "Execute action a_t and observe reward r_t and new state s_{t+1}".
        next_obs, reward, terminated, truncated, _ = self.env.step(action)
        # Algorithm 1: "Store transition (s_t, a_t, r_t, s_{t+1}) in R".
        self.buffer.add(self.obs, action, reward, next_obs, terminated, truncated)
        self._count(float(reward))
        if not warming_up:
            self._learn()
        self.obs = next_obs
        if terminated or truncated:
            self._end_episode()
        if self.steps % self.log_every == 0:
            self._log()
        if self.steps % self.eval_every == 0 and not self.diverged:
            self.evaluate()

    def _behaviour_action(self, warming_up: bool):
        """Uniform random actions until ``learning_starts`` (to fill R), then the agent's.

        Algorithm 1: "Select action a_t = mu(s_t|theta^mu) + N_t according to the current
        policy and exploration noise" (for DDPG; each agent explores its own way).
        """
        if warming_up:
            return self.env.action_space.sample()
        return self.agent.act(self.obs, explore=True)

    def _count(self, reward: float) -> None:
        self.max_abs_reward = max(self.max_abs_reward, abs(reward))
        self.ep_return += reward
        self.ep_len += 1
        self.steps += 1
        for instrument in self.callbacks:
            instrument.on_step(self)

    def _learn(self) -> None:
        """``updates_per_step`` learning steps, each on a fresh minibatch."""
        for _ in range(self.config.updates_per_step):
            if not self._update(self._minibatch()):
                return

    def _minibatch(self):
        """Algorithm 1: "Sample a random minibatch of N transitions from R" (without replay:
        only the transition just seen)."""
        cfg = self.config
        return self.buffer.sample(cfg.batch_size) if cfg.replay else self.buffer.latest(1)

    def _update(self, batch) -> bool:
        """One learning step, as the instruments may wrap it; False if it diverged."""
        update = self.agent.update
        for instrument in self.callbacks:
            update = instrument.around_update(self, update)
        stats = update(batch)
        self.updates += 1
        for key, value in stats.items():
            self._window.setdefault(key, []).append(value)
        why = problem(stats, q_limit(self.max_abs_reward, self.config.gamma), self.steps)
        if why:
            self._stop(why)
        return not why

    def _stop(self, why: str) -> None:
        self.history.status = "diverged"
        self.history.reason = (
            f"Training diverged: {why}. Try smaller learning rates, a smaller τ or γ, "
            "or switching replay and target networks on; then reset."
        )

    def _end_episode(self) -> None:
        self.history.episodes.append(
            {"step": self.steps, "return": self.ep_return, "length": self.ep_len}
        )
        self._start_episode()
        for instrument in self.callbacks:
            instrument.on_episode_end(self)

    def _log(self) -> None:
        row: dict[str, float | None] = {"step": self.steps}
        for key, values in self._window.items():
            row[key] = float(np.mean(values))
        row["target_dist"] = self.agent.target_distance()
        row["epsilon"] = self.agent.epsilon
        self.history.log(row)
        self._window = {}

    # ------------------------------------------------------------- evaluation
    def evaluate(self) -> dict[str, float]:
        """Greedy episodes on fixed starts (``evaluation.evaluate``), logged in the History,
        then handed to the instruments (``on_evaluate``).

        Also compares the critic's Q(s_t, a_t) along those episodes with the
        discounted return actually obtained from s_t (the Monte Carlo return).
        """
        watched = any(instrument.watches_evaluation for instrument in self.callbacks)
        episode: list[np.ndarray] | None = [] if watched else None
        row = evaluate(self.agent, self.eval_envs, self.config.gamma, self.steps, episode)
        row["wall_s"] = self.elapsed_s()  # evaluation time counts too
        self.history.evals.append(row)
        for instrument in self.callbacks:
            instrument.on_evaluate(self, row, episode)
        return row
