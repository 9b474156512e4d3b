"""Checkpoints: round trip, and every kind of bad file refused with a clear message."""

import io
import pickle

import numpy as np
import pytest
import torch

from ddpg_core.agents import get_algo
from ddpg_core.checkpoint import (
    CheckpointError,
    checkpoint_bytes,
    load_checkpoint,
    save_checkpoint,
    trainer_from_checkpoint,
)
from ddpg_core.trainer import Trainer


@pytest.fixture(scope="module")
def trained():
    config = get_algo("ddpg").config(learning_starts=50, batch_size=16)
    trainer = Trainer("ddpg", config, "Pendulum-v1", seed=2, eval_every=10_000)
    trainer.run(steps=200)
    return trainer


def test_round_trip_gives_the_same_actions(trained, tmp_path):
    path = tmp_path / "agent.pt"
    save_checkpoint(trained, path)
    restored = trainer_from_checkpoint(load_checkpoint(path))
    obs = np.random.default_rng(0).uniform(-1, 1, (32, 3)).astype(np.float32)
    np.testing.assert_array_equal(restored.agent.act_batch(obs), trained.agent.act_batch(obs))
    assert restored.config == trained.config and restored.env_id == "Pendulum-v1"
    state = restored.agent.critic_opt.state_dict()["state"]
    assert state  # optimiser moments came back too


def test_bytes_round_trip_for_every_algorithm():
    for algo in ("qlearning", "dqn", "dpg", "td3"):
        trainer = Trainer(algo, get_algo(algo).config(), "Pendulum-v1", eval_every=10_000)
        trainer.run(steps=50)
        restored = trainer_from_checkpoint(load_checkpoint(checkpoint_bytes(trainer)))
        obs = np.stack([trainer.obs] * 2)
        np.testing.assert_array_equal(restored.agent.act_batch(obs), trainer.agent.act_batch(obs))


class Payload:
    def __reduce__(self):  # what a malicious pickle does: call something on load
        return (print, ("owned",))


@pytest.mark.parametrize(
    ("make_bytes", "message"),
    [
        (lambda good: b"hello, I am a text file", "not a readable checkpoint"),
        (lambda good: good[: len(good) // 2], "truncated or damaged"),
        (lambda good: _torch_bytes({"weights": torch.zeros(2)}), "not a DDPG Lab checkpoint"),
        (lambda good: _torch_bytes({"x": Payload()}), "pickled Python objects"),
        (lambda good: pickle.dumps(Payload()), "not a file written by torch.save"),
    ],
)
def test_bad_files_are_refused(trained, make_bytes, message, capsys):
    with pytest.raises(CheckpointError, match=message):
        load_checkpoint(make_bytes(checkpoint_bytes(trained)))
    assert "owned" not in capsys.readouterr().out  # nothing from the file ran


def test_size_limit_and_missing_file(tmp_path, monkeypatch):
    monkeypatch.setattr("ddpg_core.checkpoint.MAX_BYTES", 10 * 2**20)
    with pytest.raises(CheckpointError, match="at most 10 MB"):
        load_checkpoint(b"x" * (10 * 2**20 + 1))
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(tmp_path / "nope.pt")


def test_contents_that_do_not_fit_are_refused(trained):
    payload = load_checkpoint(checkpoint_bytes(trained))
    payload["config"]["hidden_sizes"] = [8]
    with pytest.raises(CheckpointError, match="the agent → actor does not have the entries"):
        trainer_from_checkpoint(payload)
    payload["config"]["hidden_sizes"] = [8, 8]
    with pytest.raises(
        CheckpointError, match=r"body.0.weight should be a tensor of shape \(8, 3\)"
    ):
        trainer_from_checkpoint(payload)


def _torch_bytes(obj) -> bytes:
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()
