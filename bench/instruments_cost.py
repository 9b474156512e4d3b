"""What the look-inside instruments cost in the trainer's process (issue 16).

    PYTHONPATH=. python bench/instruments_cost.py

Prints, with the fast preset on Pendulum-v1: one update and the same update recorded
(``instruments.update.traced_update``), ``buffer_view`` of a full 100,000-transition
buffer, and one timeline snapshot's size with the fast and the paper preset, with the
number of snapshots the timeline keeps for each (``timeline.MAX_BYTES``).
"""

from __future__ import annotations

from bench.figure_cost import ms_per_call as ms
from ddpg_core.agents import get_algo
from ddpg_core.instruments.replay import buffer_view
from ddpg_core.instruments.timeline import Timeline
from ddpg_core.instruments.update import traced_update
from ddpg_core.nets import set_torch_threads
from ddpg_core.trainer import Trainer


def main() -> None:
    set_torch_threads(1)
    for preset in ("fast", "paper"):
        config = get_algo("ddpg").config(preset)
        trainer = Trainer("ddpg", config, "Pendulum-v1", callbacks=(Timeline,), eval_every=100,
                          eval_episodes=1)  # fmt: skip
        trainer.run(steps=300)
        timeline = trainer.callback(Timeline)
        size = timeline.snapshots[-1].nbytes / 1e6
        print(f"{preset}: one snapshot {size:.3f} MB; the timeline keeps at most "
              f"{timeline.limit} ({timeline.limit * size:.1f} MB)")  # fmt: skip
    trainer = Trainer("ddpg", get_algo("ddpg").config(buffer_size=100_000), "Pendulum-v1")
    trainer.run(steps=2_000)
    buffer = trainer.buffer
    buffer.size, buffer.added = buffer.capacity, 150_000  # as full as 150,000 steps leave it
    view_ms = ms(lambda: buffer_view(trainer), 50)
    print(f"buffer_view of a full 100,000-transition buffer: {view_ms:.2f} ms")
    batch = trainer.buffer.sample(128)
    agent = trainer.agent
    print(f"an update: {ms(lambda: agent.update(batch), 200):.2f} ms; recorded: "
          f"{ms(lambda: traced_update(agent, batch, step=0, update=0), 200):.2f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
