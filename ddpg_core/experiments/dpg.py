"""Guided experiments of lesson 8, DPG: what online DPG lacks, switch by switch.

Every experiment trains the lesson's DPG (actor lr 1e-4, critic lr 1e-3, OU noise σ = 0.2,
γ = 0.98) on Pendulum-v1 over the same seeds, evaluating every 500 steps on 5 fixed
starts; a run stops at its first solved evaluation (mean greedy return >= -200). The
"replay" preset brings DDPG's buffer (100,000), minibatch (128) and 500 random warm-up
steps. Online (the lesson's default) DPG is measured once, in the committed result
``online_dpg`` (``python -m ddpg_core reproduce online_dpg``), so no experiment spends a
learner's time re-running that arm.
"""

from __future__ import annotations

from collections.abc import Sequence

from ddpg_core import results
from ddpg_core.agents import get_algo
from ddpg_core.experiments import Experiment, Progress, Result
from ddpg_core.experiments.arms import Arm, arm_row, solved_count, solved_sentence, train_arms

DPG, FAST = get_algo("dpg").config(), get_algo("ddpg").config()
SEEDS = tuple(range(10))  # one batch of the batched engine
STEPS = 4_000
BOTH = Arm("DPG + replay + target networks", "dpg", dict(target_networks=True), "replay")
TAU = get_algo("dpg").config(BOTH.preset, **BOTH.changes).tau  # the target networks' τ
REPLAY_ONLY = Arm("DPG + replay, no target networks", "dpg", {}, "replay")
OUTCOMES = (
    f"It solves Pendulum within {STEPS:,} steps on every seed",
    "It solves on some seeds only",
    f"It solves on no seed within {STEPS:,} steps",
)


def _train(arm: Arm, progress: Progress,
           seeds: Sequence[int]) -> tuple[int, str, tuple[dict, ...]]:  # fmt: skip
    """The outcome index (every seed / some / none solved), the sentence, the table row."""
    runs = train_arms([arm], seeds, STEPS, progress, stop_when_solved=True)[arm.label]
    k, n = solved_count(runs), len(runs)
    outcome = 0 if k == n else (1 if k else 2)
    return outcome, solved_sentence(arm.label, runs, STEPS), (arm_row(arm.label, runs),)


def _online() -> str:
    """What the committed online runs did, and how they were measured: '0 of 5 seeds
    learned it in 20,000 steps (greedy evaluations on 10 starts every 2,000 steps)'."""
    online = results.load("online_dpg")
    solved, n, how = online["values"]["solved"], len(online["seeds"]), online["settings"]
    return (f"{solved} of {n} seeds learned it in {how['steps']:,} steps (greedy evaluations "
            f"on {how['eval_starts']} starts every {how['eval_every']:,} steps)")  # fmt: skip


def run_both(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
    outcome, measured, rows = _train(BOTH, progress, seeds)
    why = (
        "The deterministic policy gradient is the same as online; what changed is the critic "
        "it climbs. Replay feeds every update a minibatch of 128 transitions drawn from many "
        "episodes instead of the one just seen, and target networks hold the critic's target "
        f"y = r + γQ′(s′, μ′(s′)) nearly still while Q fits it (with τ = {TAU:g} they trail "
        f"about (1 − τ)/τ ≈ {(1 - TAU) / TAU:.0f} updates behind). With both, this is DDPG "
        "(lesson 9) with this page's learning "
        f"rates (the actor's {DPG.actor_lr:g} against the fast preset's {FAST.actor_lr:g}): "
        f"most seeds reach the line within {STEPS:,} steps and the rest come close, while "
        f"online, {_online()}."
    )
    return Result(outcome, measured, why, rows)


def run_replay_only(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
    outcome, measured, rows = _train(REPLAY_ONLY, progress, seeds)
    why = (
        "Replay removes the correlation of consecutive samples, but without target networks "
        "the target y = r + γQ(s′, μ(s′)) is computed by the very critic and actor being "
        "trained: every critic step moves its own target, every actor step changes μ(s′) in "
        "it, and the critic's errors feed back into what it regresses on. The actor then "
        "climbs a slope that keeps changing. The first experiment's run adds the target "
        "networks to exactly these settings."
    )
    return Result(outcome, measured, why, rows)


_SETTINGS = (
    "the lesson's DPG on Pendulum-v1 with the replay buffer on{}, seeds {}–{}, up to {:,} "
    "steps each (a run stops once solved)"
)
EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        key="dpg.both",
        question=(
            "Online DPG does not learn Pendulum. What happens with the replay buffer and the "
            "target networks both switched on?"
        ),
        outcomes=OUTCOMES,
        settings=_SETTINGS.format(
            f" and target networks (τ = {TAU:g})", SEEDS[0], SEEDS[-1], STEPS
        ),
        run=run_both,
        expected=1,
        seconds=25,  # bench/experiment_time.py, from a fresh server
        seeds=SEEDS,
    ),
    Experiment(
        key="dpg.replay_only",
        question="Is the replay buffer enough on its own, without target networks?",
        outcomes=OUTCOMES,
        settings=_SETTINGS.format(", target networks off", SEEDS[0], SEEDS[-1], STEPS),
        run=run_replay_only,
        expected=2,
        seconds=25,
        seeds=SEEDS,
    ),
)
