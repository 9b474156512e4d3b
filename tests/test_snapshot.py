"""A page's view brought up by snapshots reads as the trainer does (``serve.snapshot``)."""

import pickle

import numpy as np
import pytest

from ddpg_core.agents import get_algo
from ddpg_core.callbacks import NoiseTrace, StateRecorder
from ddpg_core.serve.snapshot import TrainerView, apply, mark, snapshot
from ddpg_core.trainer import recipe


@pytest.mark.parametrize("algo", ["ddpg", "dqn", "qlearning"])
def test_a_replica_synced_by_pickled_snapshots_matches_its_trainer(algo):
    config = get_algo(algo).config()
    build = recipe(algo, "Pendulum-v1", seed=3, eval_every=300,
                   callbacks=(StateRecorder, NoiseTrace))  # fmt: skip
    trainer, replica = build(config), TrainerView(build(config))
    for steps in (150, 400, 700):  # through the warm-up, episodes and evaluations
        trainer.run(steps=steps)
        apply(replica, pickle.loads(pickle.dumps(snapshot(trainer, mark(replica)))))
    assert replica.history.to_dict() == trainer.history.to_dict()
    assert replica.callback(NoiseTrace).points == trainer.callback(NoiseTrace).points
    assert (replica.steps, replica.updates) == (trainer.steps, trainer.updates)
    assert np.array_equal(replica.obs, trainer.obs)
    assert replica.agent.epsilon == trainer.agent.epsilon
    states = np.stack([trainer.obs, trainer.obs * 0.5])
    assert np.array_equal(replica.agent.act_batch(states), trainer.agent.act_batch(states))
    assert len(replica.callback(StateRecorder).last_episode_states) == 200


def test_a_snapshot_since_the_replicas_mark_is_small_when_nothing_changed():
    config = get_algo("ddpg").config()
    build = recipe("ddpg", "Pendulum-v1", callbacks=(NoiseTrace,))
    trainer, replica = build(config), TrainerView(build(config))
    trainer.run(steps=1200)
    apply(replica, snapshot(trainer, mark(replica)))
    again = snapshot(trainer, mark(replica))
    assert "agent" not in again and "obs" not in again
    assert not again["episodes"] and not again["noise"] and not any(again["metrics"].values())


def test_a_view_keeps_what_the_page_draws_and_lets_the_rest_go():
    """The page's view holds the agent, one env and the History; the trainer it was made
    from, with its replay buffer and evaluation envs, is collected."""
    import gc
    import weakref

    trainer = recipe("ddpg", "Pendulum-v1", callbacks=(StateRecorder,))(get_algo("ddpg").config())
    buffer, eval_env = weakref.ref(trainer.buffer), weakref.ref(trainer.eval_envs[0])
    view = TrainerView(trainer)
    assert view.agent is trainer.agent and view.callback(StateRecorder) is not None
    del trainer
    gc.collect()
    assert buffer() is None and eval_env() is None
