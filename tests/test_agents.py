"""Unit tests: each agent's update against the equation in its docstring."""

import copy

import numpy as np
import pytest
import torch

from ddpg_core.agents import (
    ALGOS,
    Agent,
    DDPGAgent,
    DQNAgent,
    QLearningAgent,
    TD3Agent,
    get_algo,
)
from ddpg_core.buffers import Batch
from ddpg_core.config import ConfigError, structural_changes
from ddpg_core.envs import make_env
from ddpg_core.nets import param_distance


def _batch(n=16, obs_dim=3, act_dim=1, seed=0, terminated=None):
    g = torch.Generator().manual_seed(seed)
    term = torch.zeros(n) if terminated is None else terminated
    action = (
        torch.rand(n, act_dim, generator=g) * 4 - 2
        if act_dim
        else torch.randint(0, 5, (n,), generator=g)
    )
    return Batch(torch.randn(n, obs_dim, generator=g), action, torch.randn(n, generator=g),
                 torch.randn(n, obs_dim, generator=g), term, torch.zeros(n))  # fmt: skip


def _ddpg(**changes):
    env = make_env("Pendulum-v1")
    return DDPGAgent(get_algo("ddpg").config(**changes), env.observation_space, env.action_space, 0)


def test_ddpg_critic_regresses_on_target_network_bootstrap():
    agent = _ddpg(tau=0.5)
    batch = _batch(terminated=torch.tensor([1.0] * 8 + [0.0] * 8))
    gamma = agent.config.gamma
    with torch.no_grad():
        q_next = agent.critic_targ(batch.next_obs, agent.actor_targ(batch.next_obs))
        y = batch.reward + gamma * (1 - batch.terminated) * q_next
        expected_loss = ((y - agent.critic(batch.obs, batch.action)) ** 2).mean().item()
    stats = agent.update(batch)
    assert stats["critic_loss"] == pytest.approx(expected_loss, rel=1e-5)


def test_ddpg_equation_methods_are_the_equations():
    agent = _ddpg()
    batch = _batch(terminated=torch.tensor([1.0] * 4 + [0.0] * 12))
    with torch.no_grad():
        q_next = agent.critic_targ(batch.next_obs, agent.actor_targ(batch.next_obs))
        y = batch.reward + agent.config.gamma * (1 - batch.terminated) * q_next
        q = agent.critic(batch.obs, batch.action)
        pi_q = agent.critic(batch.obs, agent.actor(batch.obs))
    torch.testing.assert_close(agent.critic_target(batch), y)
    loss, q_made = agent.critic_loss(batch, y)
    torch.testing.assert_close(loss, ((y - q) ** 2).mean())
    torch.testing.assert_close(q_made.detach(), q)
    torch.testing.assert_close(agent.actor_loss(batch.obs).detach(), -pi_q.mean())


def test_ddpg_actor_gradient_is_the_deterministic_policy_gradient():
    """grad_theta of -Q(s, mu(s)) = -(1/N) sum_i grad_theta mu(s_i) . grad_a Q(s_i, a)|a=mu(s_i)."""
    agent = _ddpg()
    obs = _batch(8).obs
    agent.actor.zero_grad()
    agent.actor_loss(obs).backward()
    autograd = [p.grad.clone() for p in agent.actor.parameters()]
    action = agent.actor(obs).detach().requires_grad_(True)
    (dq_da,) = torch.autograd.grad(agent.critic(obs, action).sum(), action)
    agent.actor.zero_grad()
    agent.actor(obs).backward(-dq_da / len(obs))  # the chain rule, done by hand
    for got, want in zip(autograd, (p.grad for p in agent.actor.parameters()), strict=True):
        torch.testing.assert_close(got, want)


def test_ddpg_update_runs_algorithm_1_in_order(monkeypatch):
    agent, calls = _ddpg(), []
    for name in ("critic_target", "critic_loss", "actor_loss", "update_targets"):
        method = getattr(agent, name)
        monkeypatch.setattr(agent, name, lambda *a, _m=method, _n=name: calls.append(_n) or _m(*a))
    agent.update(_batch())
    assert calls == ["critic_target", "critic_loss", "actor_loss", "update_targets"]
    assert all(p.requires_grad for p in agent.critic.parameters())  # frozen only for the actor


@pytest.mark.parametrize("name", list(ALGOS))
def test_every_agent_implements_the_agent_interface(name):
    algo = get_algo(name)
    assert issubclass(algo.agent_cls, Agent) and not algo.agent_cls.__abstractmethods__
    config = algo.config()
    for field in ("gamma", "replay", "buffer_size", "batch_size", "learning_starts"):
        assert hasattr(config, field)
    assert isinstance(config.LIVE, tuple)


def test_value_based_agents_have_no_noise_and_no_critic_loss():
    env = make_env("Pendulum-v1", discrete_actions=5)
    agent = DQNAgent(get_algo("dqn").config(n_action_bins=5), env.observation_space,
                     env.action_space, 0)  # fmt: skip
    assert agent.last_noise is None and agent.epsilon == 1.0
    assert set(agent.update(_batch(8, act_dim=0))) == {"td_loss", "q_mean"}
    assert _ddpg().epsilon is None


def test_ddpg_terminal_rows_do_not_bootstrap_but_truncated_do():
    agent = _ddpg()
    for p in agent.critic_targ.parameters():  # a target critic that says Q' = 100 everywhere
        p.data.zero_()
    agent.critic_targ.joint[-1].bias.data.fill_(100.0)
    batch = _batch(4, terminated=torch.tensor([1.0, 0.0, 1.0, 0.0]))
    batch = batch._replace(truncated=torch.tensor([0.0, 1.0, 0.0, 1.0]))
    with torch.no_grad():
        q = agent.critic(batch.obs, batch.action)
    y = batch.reward + agent.config.gamma * 100.0 * torch.tensor([0.0, 1.0, 0.0, 1.0])
    expected = ((y - q) ** 2).mean().item()
    assert agent.update(batch)["critic_loss"] == pytest.approx(expected, rel=1e-5)


def test_ddpg_actor_step_follows_grad_a_q():
    """One actor step must raise Q(s, mu(s)) and leave the critic untouched by it."""
    agent = _ddpg(critic_lr=1e-12, actor_lr=1e-3)
    batch = _batch(64)
    with torch.no_grad():
        before = agent.critic(batch.obs, agent.actor(batch.obs)).mean()
    agent.update(batch)
    with torch.no_grad():
        after = agent.critic(batch.obs, agent.actor(batch.obs)).mean()
    assert after > before


def test_ddpg_soft_update_moves_targets_by_tau():
    agent = _ddpg(tau=0.25)
    d0 = agent.target_distance()
    assert d0 == 0.0  # targets start as copies
    agent.update(_batch())
    d1 = param_distance(agent.actor, agent.actor_targ) + param_distance(
        agent.critic, agent.critic_targ
    )
    assert 0 < d1 == pytest.approx(agent.target_distance())


def test_ddpg_hard_copy_every_c_updates_instead_of_soft_updates():
    agent = _ddpg(target_copy_every=3)
    distances = []
    for _ in range(6):
        agent.update(_batch())
        distances.append(agent.target_distance())
    assert distances[2] == distances[5] == 0.0  # copied at the 3rd and 6th update
    assert distances[0] > 0 and distances[3] > 0 and distances[1] > distances[0]  # else still


def test_ddpg_without_targets_bootstraps_from_online_nets():
    agent = _ddpg(target_networks=False)
    batch = _batch()
    with torch.no_grad():
        y = batch.reward + agent.config.gamma * agent.critic(
            batch.next_obs, agent.actor(batch.next_obs)
        )
        expected = ((y - agent.critic(batch.obs, batch.action)) ** 2).mean().item()
    assert agent.update(batch)["critic_loss"] == pytest.approx(expected, rel=1e-5)
    assert agent.target_distance() is None


def test_ddpg_exploration_noise_is_scaled_and_clipped():
    agent = _ddpg(noise="gaussian", sigma=5.0)
    actions = np.array([agent.act(np.zeros(3, np.float32), explore=True) for _ in range(200)])
    assert actions.min() == -2.0 and actions.max() == 2.0
    greedy = agent.act(np.zeros(3, np.float32), explore=False)
    np.testing.assert_allclose(greedy, agent.act_batch(np.zeros((1, 3), np.float32))[0])


def test_ddpg_live_config_changes_optimisers_and_noise():
    agent = _ddpg()
    new = get_algo("ddpg").config(actor_lr=5e-4, critic_lr=2e-3, noise="ou", sigma=0.3, theta=0.4)
    assert structural_changes(agent.config, new) == []
    agent.configure(new)
    assert agent.actor_opt.param_groups[0]["lr"] == 5e-4
    assert agent.critic_opt.param_groups[0]["lr"] == 2e-3
    assert (agent.noise.sigma, agent.noise.theta) == (0.3, 0.4)
    assert structural_changes(new, get_algo("ddpg").config(hidden_sizes=(32,))) == ["hidden_sizes"]


def test_dqn_td_target_uses_max_of_target_network():
    env = make_env("Pendulum-v1", discrete_actions=5)
    cfg = get_algo("dqn").config(n_action_bins=5)
    agent = DQNAgent(cfg, env.observation_space, env.action_space, 0)
    batch = _batch(8, act_dim=0)
    with torch.no_grad():
        y = batch.reward + cfg.gamma * agent.q_targ(batch.next_obs).max(1).values
        q = agent.q_net(batch.obs).gather(1, batch.action[:, None])[:, 0]
        expected = torch.nn.functional.smooth_l1_loss(q, y).item()
    assert agent.update(batch)["td_loss"] == pytest.approx(expected, rel=1e-5)


def test_dqn_copies_target_every_n_steps_and_epsilon_decays():
    env = make_env("Pendulum-v1", discrete_actions=5)
    cfg = get_algo("dqn").config(n_action_bins=5, target_update_every=10, epsilon_decay_steps=100)
    agent = DQNAgent(cfg, env.observation_space, env.action_space, 0)
    obs = np.zeros(3, np.float32)
    for _ in range(9):
        agent.act(obs, explore=True)
        agent.update(_batch(8, act_dim=0))
    assert agent.target_distance() > 0  # 9 steps: no copy yet
    agent.act(obs, explore=True)
    agent.update(_batch(8, act_dim=0))
    assert agent.target_distance() == 0.0  # the 10th step copied theta into theta^-
    assert agent.epsilon == pytest.approx(1.0 + (0.05 - 1.0) * 9 / 100)


def test_tabular_update_is_the_q_learning_rule():
    env = make_env("Pendulum-v1", discrete_actions=3, discrete_obs=(5, 5))
    cfg = get_algo("qlearning").config(alpha=0.5, gamma=0.9, n_action_bins=3, obs_bins=(5, 5))
    agent = QLearningAgent(cfg, env.observation_space, env.action_space, 0)
    agent.q[7] = [1.0, 4.0, 2.0]
    agent.q[3, 1] = 2.0
    batch = Batch(torch.tensor([[3.0]]), torch.tensor([1]), torch.tensor([-1.0]),
                  torch.tensor([[7.0]]), torch.tensor([0.0]), torch.tensor([0.0]))  # fmt: skip
    agent.update(batch)
    assert agent.q[3, 1] == pytest.approx(2.0 + 0.5 * (-1.0 + 0.9 * 4.0 - 2.0))
    assert agent.last_update["td_error"] == pytest.approx(-1.0 + 0.9 * 4.0 - 2.0)
    terminal = batch._replace(terminated=torch.tensor([1.0]))
    q_before = agent.q[3, 1]
    agent.update(terminal)
    assert agent.q[3, 1] == pytest.approx(q_before + 0.5 * (-1.0 - q_before))


@pytest.mark.parametrize(
    ("algo", "changes", "message"),
    [
        ("ddpg", {"tau": 1.5}, r"tau must be in \(0, 1\]; got 1.5"),
        ("ddpg", {"tau": 0.0}, "tau must be in"),
        ("ddpg", {"gamma": -0.1}, r"gamma must be in \[0, 1\]"),
        ("ddpg", {"noise": "pink"}, "noise must be one of ou, gaussian"),
        ("ddpg", {"hidden_sizes": ()}, "hidden_sizes must be"),
        (
            "ddpg",
            {"critic_action_layer": 2, "hidden_sizes": (64,)},
            "hidden_sizes must be 2 to 4 layer widths",
        ),
        ("ddpg", {"batch_size": 0}, "batch_size must be in"),
        ("ddpg", {"actor_lr": float("nan")}, "actor_lr must be in"),
        ("dqn", {"n_action_bins": 1}, "n_action_bins must be in"),
        ("qlearning", {"obs_bins": (1, 5)}, "obs_bins must give 2 or more"),
        ("qlearning", {"alpha": 0}, "alpha must be in"),
        ("ddpg", {"taus": 0.1}, "unexpected keyword argument 'taus'"),
        ("td3", {"policy_delay": 0}, r"policy_delay must be in \[1, 100\]"),
        ("td3", {"target_noise": -0.1}, "target_noise must be in"),
        ("td3", {"target_networks": False}, "TD3 needs its target networks"),
    ],
)
def test_configs_reject_bad_values_in_plain_words(algo, changes, message):
    with pytest.raises(ConfigError, match=message):
        get_algo(algo).config(**changes)


def test_presets():
    paper = get_algo("ddpg").config("paper")
    assert (paper.hidden_sizes, paper.critic_action_layer, paper.tau) == ((400, 300), 2, 1e-3)
    assert (paper.actor_lr, paper.critic_lr, paper.critic_weight_decay) == (1e-4, 1e-3, 1e-2)
    assert (paper.noise, paper.theta, paper.sigma, paper.batch_size) == ("ou", 0.15, 0.2, 64)
    with pytest.raises(ConfigError, match="no preset"):
        get_algo("dqn").config("paper")


def test_dpg_is_ddpg_without_stabilisers():
    cfg = get_algo("dpg").config()
    assert not cfg.replay and not cfg.target_networks and cfg.batch_size == 1
    assert set(ALGOS) == {"qlearning", "dqn", "dpg", "ddpg", "td3"}


def test_agents_refuse_the_wrong_kind_of_space():
    env = make_env("Pendulum-v1", discrete_actions=3)
    with pytest.raises(TypeError, match="continuous"):
        DDPGAgent(get_algo("ddpg").config(), env.observation_space, env.action_space, 0)


def _td3(**changes):
    env = make_env("Pendulum-v1")
    return TD3Agent(get_algo("td3").config(**changes), env.observation_space, env.action_space, 0)


def test_td3_target_is_the_smaller_twin_at_the_smoothed_clipped_action():
    """y = r + gamma (1 - d) min_j Q'_j(s', clip(mu'(s') + clip(eps, -c, c), low, high))."""
    agent = _td3(target_noise=0.7, target_noise_clip=0.4)
    batch = _batch(32, terminated=torch.tensor([1.0] * 8 + [0.0] * 24))
    replay = torch.Generator().set_state(agent.smoothing.get_state())  # the same eps again
    with torch.no_grad():
        mu = agent.actor_targ(batch.next_obs)
        eps = (torch.randn(mu.shape, generator=replay) * 0.7).clamp(-0.4, 0.4)
        a = (mu + 2.0 * eps).clamp(-2.0, 2.0)  # Pendulum: torque in [-2, 2], half range 2
        q1, q2 = agent.critic_targ(batch.next_obs, a), agent.critic2_targ(batch.next_obs, a)
        y = batch.reward + agent.config.gamma * (1 - batch.terminated) * torch.minimum(q1, q2)
    assert not torch.equal(q1, q2)  # the twins start from different weights
    torch.testing.assert_close(agent.critic_target(batch), y)
    loss, q_made = agent.critic_loss(batch, y)
    with torch.no_grad():
        q = agent.critic(batch.obs, batch.action)
        both = ((y - q) ** 2).mean() + ((y - agent.critic2(batch.obs, batch.action)) ** 2).mean()
    torch.testing.assert_close(loss.detach(), both)
    torch.testing.assert_close(q_made.detach(), q)


def test_td3_without_smoothing_noise_targets_the_target_actors_action():
    agent = _td3(target_noise=0.0)
    batch = _batch(16)
    with torch.no_grad():
        a = agent.actor_targ(batch.next_obs)
        q1, q2 = agent.critic_targ(batch.next_obs, a), agent.critic2_targ(batch.next_obs, a)
        q = torch.minimum(q1, q2)
    torch.testing.assert_close(agent.critic_target(batch), batch.reward + agent.config.gamma * q)


def _moved(before, module):
    """Did any of ``module``'s parameters change since ``before`` (their clones)?"""
    return any(not torch.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))


def _clone(module):
    return [p.clone() for p in module.parameters()]


def test_td3_moves_actor_and_targets_only_on_every_dth_critic_update():
    agent = _td3(policy_delay=3, tau=0.5)
    moved = []
    for i in range(6):
        actor, critic2 = _clone(agent.actor), _clone(agent.critic2)
        stats = agent.update(_batch(seed=i))
        assert np.isfinite(stats["actor_loss"]) and _moved(critic2, agent.critic2)
        moved.append(_moved(actor, agent.actor))
    assert moved == [False, False, True, False, False, True]
    assert agent.target_updates == 2  # the targets moved with the actor
    assert agent.target_distance() == pytest.approx(
        param_distance(agent.actor, agent.actor_targ)
        + param_distance(agent.critic, agent.critic_targ)
        + param_distance(agent.critic2, agent.critic2_targ)
    )


def test_td3_with_one_critic_step_per_actor_step_updates_both_every_time():
    agent = _td3(policy_delay=1)
    actor = _clone(agent.actor)
    agent.update(_batch())
    assert _moved(actor, agent.actor)
    assert all(p.requires_grad for p in agent.critic2.parameters())  # unfrozen after the actor


def test_td3_same_seed_same_updates_and_a_state_dict_resumes_its_noise_and_delay():
    a, b = _td3(), _td3()
    for i in range(3):
        assert a.update(_batch(seed=i)) == b.update(_batch(seed=i))
    resumed = _td3()
    resumed.load_state_dict(copy.deepcopy(a.state_dict()))  # as a checkpoint's bytes do
    assert resumed.critic_updates == 3
    assert a.update(_batch(seed=9)) == resumed.update(_batch(seed=9))
