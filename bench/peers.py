"""Stable-Baselines3 learners judged by this project's own evaluation (for the benches).

`PeerAgent` lets `ddpg_core.evaluation` play an SB3 model's greedy episodes: the same
10 fixed starts, the same returns, the same critic-against-return figures as ours.
`td3_evals` trains SB3's TD3 on any env id with a DDPG config's sizes and settings and
returns its evaluations in the shape of `Trainer.history.evals`.
"""

from __future__ import annotations

import numpy as np

from ddpg_core.envs import make_env
from ddpg_core.evaluation import evaluate


class PeerAgent:
    """Stable-Baselines3's model seen through the act_batch interface of our evaluation."""

    def __init__(self, model) -> None:
        self.model = model

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        return self.model.predict(obs, deterministic=True)[0]

    def q_values(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """TD3's first critic (the one its actor follows); zeros for models without one."""
        critic = getattr(self.model, "critic", None)
        if critic is None:
            return np.zeros(len(obs))
        import torch

        with torch.no_grad():
            obs_t, act_t = torch.as_tensor(obs), torch.as_tensor(actions)
            return critic.q1_forward(obs_t, act_t).squeeze(-1).numpy()


def td3_evals(env_id: str, seed: int, steps: int, config, eval_every: int = 500) -> list[dict]:
    """SB3's TD3 for `steps` env steps with `config`'s (a DDPGConfig or TD3Config) network
    sizes, γ, τ, learning rate (the critic's, for both networks: SB3 takes one), batch,
    buffer, warm-up and Gaussian noise σ; TD3's own extras (two critics, delayed actor,
    target smoothing) from a TD3Config, else at SB3's defaults. Evaluated every
    `eval_every` steps on 10 fixed starts, as `Trainer` evaluates ours."""
    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    env, eval_envs = make_env(env_id), [make_env(env_id) for _ in range(10)]
    act_dim = env.action_space.shape[0]
    half_range = (env.action_space.high - env.action_space.low) / 2
    evals: list[dict] = []

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % eval_every == 0:
                agent = PeerAgent(self.model)
                evals.append(evaluate(agent, eval_envs, config.gamma, self.num_timesteps))
            return True

    model = TD3(
        "MlpPolicy",
        env,
        learning_rate=config.critic_lr,
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        batch_size=config.batch_size,
        tau=config.tau,
        gamma=config.gamma,
        action_noise=NormalActionNoise(np.zeros(act_dim), config.sigma * half_range),
        policy_kwargs={"net_arch": list(config.hidden_sizes)},
        policy_delay=getattr(config, "policy_delay", 2),
        target_policy_noise=getattr(config, "target_noise", 0.2),
        target_noise_clip=getattr(config, "target_noise_clip", 0.5),
        seed=seed,
        device="cpu",
    )
    model.learn(total_timesteps=steps, callback=Evaluate())
    return evals
