"""The five learners, one file each, and a registry the trainer, CLI and app share.

Every agent implements ``base.Agent`` and every config ``base.AgentConfig``. An ``Algo``
record says how to build one algorithm: its config class, its agent class, its presets,
and which of its config fields bin the environment for it (value-based methods need a
finite action set; tabular Q-learning a finite state set too).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ddpg_core.agents.base import Agent, AgentConfig
from ddpg_core.agents.ddpg import PRESETS as DDPG_PRESETS
from ddpg_core.agents.ddpg import DDPGAgent, DDPGConfig
from ddpg_core.agents.dpg import PRESETS as DPG_PRESETS
from ddpg_core.agents.dpg import DPGAgent, DPGConfig
from ddpg_core.agents.dqn import DQNAgent, DQNConfig
from ddpg_core.agents.tabular_q import QLearningAgent, QLearningConfig
from ddpg_core.agents.td3 import PRESETS as TD3_PRESETS
from ddpg_core.agents.td3 import TD3Agent, TD3Config
from ddpg_core.config import ConfigError, build


@dataclass(frozen=True)
class Algo:
    """How to build one algorithm: its config, its agent, how its env must be wrapped."""

    name: str
    title: str
    config_cls: type[AgentConfig]
    agent_cls: type[Agent]
    presets: dict[str, dict] = field(default_factory=dict)
    bins_actions: bool = False  # make_env(discrete_actions=config.n_action_bins)
    bins_states: bool = False  # make_env(discrete_obs=config.obs_bins)

    def env_options(self, config: AgentConfig) -> dict[str, Any]:
        """Wrapper options for ``make_env``: the bins this algorithm needs, from its config."""
        options = {}
        if self.bins_actions:
            options["discrete_actions"] = config.n_action_bins
        if self.bins_states:
            options["discrete_obs"] = config.obs_bins
        return options

    def config(self, preset: str | None = None, **changes: Any) -> AgentConfig:
        """A validated config from an optional preset plus overrides."""
        if preset is not None and preset not in self.presets:
            have = ", ".join(self.presets) or "none"
            raise ConfigError(f"{self.name} has no preset {preset!r} (presets: {have})")
        return build(self.config_cls, **{**self.presets.get(preset, {}), **changes})


ALGOS: dict[str, Algo] = {
    a.name: a
    for a in (
        Algo(
            "qlearning",
            "Tabular Q-learning",
            QLearningConfig,
            QLearningAgent,
            bins_actions=True,
            bins_states=True,
        ),
        Algo("dqn", "DQN", DQNConfig, DQNAgent, bins_actions=True),
        Algo("dpg", "DPG (online actor-critic)", DPGConfig, DPGAgent, DPG_PRESETS),
        Algo("ddpg", "DDPG", DDPGConfig, DDPGAgent, DDPG_PRESETS),
        Algo("td3", "TD3 (twin delayed DDPG)", TD3Config, TD3Agent, TD3_PRESETS),
    )
}


def get_algo(name: str) -> Algo:
    if name not in ALGOS:
        raise ConfigError(f"unknown algorithm {name!r}; choose one of {', '.join(ALGOS)}")
    return ALGOS[name]


__all__ = [
    "ALGOS", "Agent", "AgentConfig", "Algo", "DDPGAgent", "DDPGConfig", "DPGAgent", "DPGConfig",
    "DQNAgent", "DQNConfig", "QLearningAgent", "QLearningConfig", "TD3Agent", "TD3Config",
    "get_algo",
]  # fmt: skip
