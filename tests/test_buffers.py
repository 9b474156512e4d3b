"""Unit tests: the replay buffer ring, and the batched engine's K rings against it."""

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch

from ddpg_core.buffers import Batch, ReplayBuffer, ReplayRings


def _fill(buffer, n, start=0):
    for i in range(start, start + n):
        buffer.add(
            np.full(2, i), np.array([i / 10]), float(i), np.full(2, i + 1), i % 5 == 0, i % 7 == 0
        )


def test_len_counts_what_it_holds_and_oldest_is_dropped():
    buffer = ReplayBuffer(capacity=4, obs_dim=2, act_dim=1, seed=0)
    assert len(buffer) == 0
    _fill(buffer, 3)
    assert len(buffer) == 3
    _fill(buffer, 3, start=3)  # 6 added into 4 slots: 0 and 1 are gone
    assert len(buffer) == 4
    assert sorted(buffer.reward.tolist()) == [2.0, 3.0, 4.0, 5.0]


def test_sample_returns_named_tensors_kept_apart():
    buffer = ReplayBuffer(100, 2, 1, seed=0)
    _fill(buffer, 50)
    batch = buffer.sample(32)
    assert isinstance(batch, Batch)
    assert batch._fields == ("obs", "action", "reward", "next_obs", "terminated", "truncated")
    assert batch.obs.shape == (32, 2) and batch.action.shape == (32, 1)
    assert all(isinstance(t, torch.Tensor) for t in batch)
    ids = batch.reward.long()
    # each row stays one transition: fields agree with how it was stored
    torch.testing.assert_close(batch.next_obs[:, 0], batch.obs[:, 0] + 1)
    assert torch.equal(batch.terminated, (ids % 5 == 0).float())
    assert torch.equal(batch.truncated, (ids % 7 == 0).float())


def test_same_seed_same_samples_and_only_stored_rows():
    a, b = ReplayBuffer(10, 2, 1, seed=3), ReplayBuffer(10, 2, 1, seed=3)
    _fill(a, 6)
    _fill(b, 6)
    sa, sb = a.sample(64), b.sample(64)
    assert torch.equal(sa.reward, sb.reward)
    assert set(sa.reward.tolist()) <= {0.0, 1.0, 2.0, 3.0, 4.0, 5.0}


def test_latest_gives_most_recent_in_order_across_wraparound():
    buffer = ReplayBuffer(4, 2, 1)
    _fill(buffer, 6)
    assert buffer.latest(3).reward.tolist() == [3.0, 4.0, 5.0]
    assert buffer.latest(1).reward.tolist() == [5.0]


def test_discrete_actions_are_integers():
    buffer = ReplayBuffer(4, 1, act_dim=0)
    buffer.add(np.array([3]), 2, -1.0, np.array([4]), False, False)
    assert buffer.sample(2).action.dtype == torch.int64


def test_errors():
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, 2, 1)
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(3, 2, 1).sample(1)


def test_k_rings_sample_as_k_replay_buffers_with_the_same_seeds():
    sizes, seeds = (5, 50, 8), (11, 12, 13)  # agent 0's ring wraps twice, agent 1's never
    configs = [SimpleNamespace(buffer_size=n, replay=True) for n in sizes]
    configs.append(SimpleNamespace(buffer_size=100, replay=False))  # learns from its last step
    space = gym.spaces.Box(-1.0, 1.0, (2,))
    rings = ReplayRings(configs, space, gym.spaces.Box(-1.0, 1.0, (1,)), [*seeds, 14], None)
    singles = [ReplayBuffer(n, 2, 1, seed=s) for n, s in zip(sizes, seeds, strict=True)]
    for i in range(12):
        transition = (np.full(2, i), np.array([i / 10]), float(i), np.full(2, i + 1), i % 5 == 0)
        rings.add(*(np.stack([x] * 4) for x in transition))
        for single in singles:
            single.add(*transition, False)
        for _ in range(2):  # draws interleaved with adds, as in training
            batch = rings.sample(16)
            for k, single in enumerate(singles):
                one = single.sample(16)
                for field in ("obs", "action", "reward", "next_obs", "terminated"):
                    assert torch.equal(getattr(batch, field)[k], getattr(one, field)), (i, k)
            assert batch.reward[3].tolist() == [float(i)] * 16
