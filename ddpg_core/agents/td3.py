r"""Twin Delayed DDPG, TD3 (Fujimoto, van Hoof and Meger, 2018, arXiv:1802.09477).

DDPG (ddpg.py) with three changes, each aimed at the critic's overestimation: the actor
climbs the critic's slope, so it seeks out actions where the critic is wrong upwards,
and the target y copies those errors into the values of other states.

1. **Clipped double Q-learning.** Two critics Q_1, Q_2, each with a target network; both
   regress on one target that takes the smaller of the two target critics:

       y_i = r_i + gamma * (1 - terminated_i) * min_{j=1,2} Q'_j(s_{i+1}, a~_{i+1})
       L   = 1/N sum_i (y_i - Q_1(s_i, a_i))^2 + 1/N sum_i (y_i - Q_2(s_i, a_i))^2

2. **Delayed policy updates.** The actor and all the target networks move only on every
   d-th critic update (``policy_delay``, the paper's d = 2), so the actor climbs a
   critic whose errors have had time to shrink. The actor follows Q_1 alone:

       grad_{theta^mu} J ~= 1/N sum_i grad_a Q_1(s_i, a)|_{a=mu(s_i)} grad_{theta^mu} mu(s_i)

3. **Target policy smoothing.** The target's action is mu'(s') plus clipped noise, so the
   target averages Q' over nearby actions and a narrow spike in the critic cannot be
   exploited:

       a~ = clip(mu'(s') + clip(eps, -c, c), low, high),   eps ~ N(0, sigma~^2)

   (the paper: sigma~ = 0.2, c = 0.5; here both in units of half the action range).

Everything else is DDPG's: replay, Polyak-averaged targets, Gaussian or OU exploration.
DDPG's ``update`` runs the steps in their order; ``critic_target`` (y, changes 1 and 3),
``critic_loss`` (L, change 1) and ``actor_turn`` (change 2) are the only ones that differ
(``add_critics`` and ``critic_pairs`` give DDPG the twin to build and update beside Q); the
comments "TD3 change n" mark where each change happens, and "Algorithm 1" comments name the
lines of the TD3 paper's pseudocode. Its noise eps comes from a
generator seeded with the agent, so the same seed gives the same run.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import torch

from ddpg_core.agents.ddpg import PRESETS as DDPG_PRESETS
from ddpg_core.agents.ddpg import DDPGAgent, DDPGConfig
from ddpg_core.buffers import Batch
from ddpg_core.config import ConfigError, check_range, knob
from ddpg_core.nets import Critic, evaluating


@dataclass(frozen=True)
class TD3Config(DDPGConfig):
    """DDPG's hyperparameters and TD3's three. The defaults are DDPG's fast preset."""

    LIVE: ClassVar[tuple[str, ...]] = (
        *DDPGConfig.LIVE, "policy_delay", "target_noise", "target_noise_clip",
    )  # fmt: skip

    policy_delay: int = knob(2, "d: the actor and the targets move on every d-th critic update")
    target_noise: float = knob(
        0.2, "sigma~ of the target policy smoothing noise, in units of half the action range"
    )
    target_noise_clip: float = knob(0.5, "c: the smoothing noise is clipped to [-c, c]")

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("policy_delay", self.policy_delay, 1, 100)
        check_range("target_noise", self.target_noise, 0, 5)
        check_range("target_noise_clip", self.target_noise_clip, 0, 5)
        if not self.target_networks:
            raise ConfigError("TD3 needs its target networks: target_networks must be true")


PRESETS: dict[str, dict] = {
    # DDPG's fast preset, with TD3's three changes at the paper's d, sigma~ and c.
    "fast": dict(DDPG_PRESETS["fast"]),
    # DDPG's cart preset with the actor following every critic update (d = 1) at half
    # DDPG's actor rate: of the settings tried on the balance task (BENCHMARKS.md, "TD3 on
    # the cart"), the one that solved on every seed and then held on the most; with d = 2
    # it solved too slowly there.
    "cart": dict(DDPG_PRESETS["cart"], policy_delay=1, actor_lr=5e-4),
}


class TD3Agent(DDPGAgent):
    """DDPG's actor, critic and targets, a twin critic Q_2 with its target, one optimiser
    for both critics, and the generator of the target smoothing noise."""

    config_cls = TD3Config
    MODULES: ClassVar[tuple[str, ...]] = (*DDPGAgent.MODULES, "critic2", "critic2_targ")

    def __init__(self, config: TD3Config, obs_space: gym.Space, act_space: gym.Space, seed: int):
        super().__init__(config, obs_space, act_space, seed)
        self.smoothing = torch.Generator().manual_seed(seed + 3)
        self._low = torch.as_tensor(self.low, dtype=torch.float32)
        self._high = torch.as_tensor(self.high, dtype=torch.float32)
        self._half = torch.as_tensor(self.half_range, dtype=torch.float32)
        self.critic_updates = 0  # counts toward policy_delay (kept in checkpoints)

    def add_critics(self, obs_dim: int, act_dim: int, seed: int) -> None:
        """Algorithm 1: "Initialize critic networks Q_theta1, Q_theta2 ... with random
        parameters" and "target networks theta'_2 <- theta_2" (TD3 change 1)."""
        config = self.config
        twin_gen = torch.Generator().manual_seed(seed + 2)
        self.critic2 = Critic(
            obs_dim, act_dim, config.hidden_sizes, twin_gen, config.critic_action_layer,
            config.batch_norm,
        )  # fmt: skip
        self.critic2_targ = copy.deepcopy(self.critic2).requires_grad_(False).eval()

    def critic_pairs(self) -> list[tuple[Critic, Critic]]:
        """(Q_1, Q'_1) and (Q_2, Q'_2): DDPG builds one optimiser and one Polyak step over both."""
        return [*super().critic_pairs(), (self.critic2, self.critic2_targ)]

    def actor_turn(self) -> bool:
        """TD3 change 2, Algorithm 1: "if t mod d then" update the actor (by the
        deterministic policy gradient, on Q_1 alone) and the targets ("theta'_j <- tau
        theta_j + (1 - tau) theta'_j, phi' <- tau phi + (1 - tau) phi'"): on every d-th
        critic update. DDPG's ``update`` asks it after each critic step."""
        self.critic_updates += 1
        return self.critic_updates % self.config.policy_delay == 0

    @torch.no_grad()
    def critic_target(self, batch: Batch) -> torch.Tensor:
        """y_i = r_i + gamma (1 - d_i) min_j Q'_j(s_{i+1}, a~_{i+1}), TD3 changes 1 and 3."""
        with evaluating(self.actor_targ, self.critic_targ, self.critic2_targ):
            mu_next = self.actor_targ(batch.next_obs)
            # TD3 change 3: target policy smoothing, a~ = clip(mu'(s') + clip(eps, -c, c)).
            eps = torch.randn(mu_next.shape, generator=self.smoothing) * self.config.target_noise
            clip = self.config.target_noise_clip
            a_next = mu_next + self._half * eps.clamp(-clip, clip)
            a_next = torch.maximum(torch.minimum(a_next, self._high), self._low)
            # TD3 change 1: clipped double Q, the smaller of the two target critics.
            q_next = torch.minimum(
                self.critic_targ(batch.next_obs, a_next), self.critic2_targ(batch.next_obs, a_next)
            )
        return batch.reward + self.config.gamma * (1.0 - batch.terminated) * q_next

    def critic_loss(self, batch: Batch, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """L = mean (y - Q_1)^2 + mean (y - Q_2)^2; returns L and Q_1(s_i, a_i)."""
        q1 = self.critic(batch.obs, batch.action)
        q2 = self.critic2(batch.obs, batch.action)
        return ((y - q1) ** 2).mean() + ((y - q2) ** 2).mean(), q1

    def state_dict(self) -> dict:
        counters = {"critic_updates": self.critic_updates, "smoothing": self.smoothing.get_state()}
        return {**super().state_dict(), "counters": counters}

    def load_state_dict(self, state: dict) -> None:
        state = dict(state)
        counters = state.pop("counters", None)
        super().load_state_dict(state)
        if counters is not None:
            self.critic_updates = int(counters["critic_updates"])
            self.smoothing.set_state(counters["smoothing"])
