"""Guided experiments of lesson 6: linear value functions first, then DQN on Pendulum-v1
with 9 torques and what its two stabilisers are for.

The first two need no network and take a second or two. ``dqn.aggregation``: gradient
Monte Carlo with state aggregation into 10 or 50 groups on the 1000-state walk, runs on
seeds 0-9. ``dqn.baird``: off-policy semi-gradient TD(0) on Baird's counterexample and each
leg of the deadly triad removed, runs on seeds 0-4 (``ddpg_core.tabular.linear``).

The DQN ones each train the lesson's default DQN (replay buffer, target network copied
every 500 steps) beside one stabiliser switched off, on seeds 0-4, for the whole budget
(no stop at the first solved evaluation, a mean greedy return >= -200, so a run that
solves and loses it shows: ``arms.sweep``), evaluating every 500 steps on 5 fixed starts.
"""

from __future__ import annotations

from collections.abc import Sequence

from ddpg_core.experiments import Experiment, Progress, Result
from ddpg_core.experiments.arms import Arm, outcome, sweep
from ddpg_core.tabular.linear import (
    BAIRD_BOUND,
    BAIRD_VARIANTS,
    WALK,
    aggregation,
    baird_run,
    best_weights,
    linear_runs,
    rms_error,
)

SEEDS = tuple(range(5))  # single Trainers, not a batch: what a learner's wait allows
STEPS = 7_000
DEFAULT = Arm("DQN (replay and target network)", "dqn")


def _compare(change: Arm, progress: Progress,
             seeds: Sequence[int]) -> tuple[int, str, tuple[dict, ...]]:  # fmt: skip
    """Train the default and ``change``; the outcome index, the measured text, table rows."""
    found = sweep(DEFAULT, (change,), seeds, STEPS, progress)
    runs = found.runs
    return outcome(runs[DEFAULT.label], runs[change.label], STEPS), found.measured, found.rows


NO_TARGET = Arm("no target network (y from θ itself)", "dqn", dict(target_network=False))


def run_no_target(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
    outcome, measured, rows = _compare(NO_TARGET, progress, seeds)
    why = (
        "Without θ⁻ the target y = r + γ max Q(s′, a′ | θ) moves with every update. "
        "Neighbouring states s and s′ are similar, so an update that raises Q(s, a) also "
        "raises Q(s′, ·) and with it the next target: the network chases its own estimates "
        "(Mnih et al., 2015, give this reason). The target network holds y still for 500 "
        "steps at a time, which turns each stretch into an ordinary regression."
    )
    return Result(outcome, measured, why, rows)


NO_REPLAY = Arm(
    "no replay (each update on the step just seen)", "dqn",
    dict(replay=False, learning_starts=0),
)  # fmt: skip


def run_no_replay(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
    outcome, measured, rows = _compare(NO_REPLAY, progress, seeds)
    why = (
        "Without replay each update learns from one transition, the one just seen, and then "
        "forgets it: 64 times fewer samples per update than a minibatch, each used once. "
        "Consecutive transitions are nearly the same state, so a run of updates all pull the "
        "network the same way and undo what it learnt elsewhere. Replay reuses every "
        "transition many times in random, nearly independent minibatches, which is "
        "legitimate only because Q-learning is off-policy."
    )
    return Result(outcome, measured, why, rows)


def _settings(change: str) -> str:
    return (
        f"the lesson's default DQN beside {change}, seeds {SEEDS[0]}–{SEEDS[-1]}, "
        f"{STEPS:,} steps each (no stop at the first solve: a mean greedy return of −200 or "
        "better on 5 fixed starts, evaluated every 500 steps)"
    )


# ------------------------------------------------------------ linear: 10 or 50 groups
AGG_GROUPS, AGG_ALPHA, AGG_RUNS, AGG_EPISODES = (10, 50), 0.002, 10, 300
SAME = 0.01  # RMS errors closer than this count as "about the same"


def run_aggregation(progress: Progress) -> Result:
    truth, mu = WALK.true_values(), WALK.on_policy_distribution()
    final, best = {}, {}
    for i, groups in enumerate(AGG_GROUPS):
        progress(i / len(AGG_GROUPS), f"gradient Monte Carlo with {groups} groups")
        X = aggregation(groups)
        final[groups] = linear_runs(X, "mc", AGG_ALPHA, AGG_RUNS, AGG_EPISODES).final_error()
        best[groups] = float(rms_error(best_weights(X, truth, mu)[None], X, truth, mu)[0])
    progress(1.0, "done")
    few, many = AGG_GROUPS
    gap = final[few] - final[many]
    result = 2 if abs(gap) < SAME else (0 if gap < 0 else 1)
    measured = (
        f"RMS error after {AGG_EPISODES} episodes, averaged over {AGG_RUNS} runs: "
        f"{final[few]:.3f} with {few} groups, {final[many]:.3f} with {many}. The lowest "
        f"error each could reach (the best w for its features): {best[few]:.3f} and "
        f"{best[many]:.3f}."
    )
    why = (
        f"{many} groups can draw the true values more closely: a staircase of {many} "
        f"steps is nearer the line than one of {few}. But each of its weights is the value "
        f"of {WALK.n_states // many} states only, met about {many // few} times less often "
        f"than a group of {WALK.n_states // few}, so at the same α it has averaged far "
        "fewer noisy returns after the same episodes. Generalising more is learning from "
        "more visits at once, at the price of a coarser answer: the coarse features win "
        "early, the fine ones later."
    )
    rows = tuple({"groups": g, "RMS error": f"{final[g]:.3f}", "lowest possible":
                  f"{best[g]:.3f}"} for g in AGG_GROUPS)  # fmt: skip
    return Result(result, measured, why, rows)


# ------------------------------------------------------------ Baird's counterexample
BAIRD_SEEDS, BAIRD_STEPS, BAIRD_ALPHA = tuple(range(5)), 5_000, 0.01


def _baird_outcome(triad: int, removed: int, seeds: int) -> int:
    """The outcome from the counts of diverged runs: the triad's and the others' (of 3 x)."""
    if removed:
        return 3
    if triad == seeds:
        return 2
    return 1 if triad else 0


def run_baird(progress: Progress) -> Result:
    runs = {}
    for i, variant in enumerate(BAIRD_VARIANTS):
        progress(i / len(BAIRD_VARIANTS), BAIRD_VARIANTS[variant])
        runs[variant] = baird_run(variant, BAIRD_STEPS, BAIRD_ALPHA, runs=len(BAIRD_SEEDS))
    progress(1.0, "done")
    n = len(BAIRD_SEEDS)
    triad = runs["triad"].diverged
    removed = sum(runs[v].diverged for v in BAIRD_VARIANTS if v != "triad")
    result = _baird_outcome(triad, removed, n)
    steps = [s for s in runs["triad"].diverged_at if s is not None]
    largest = max(float(runs[v].norms.max()) for v in BAIRD_VARIANTS if v != "triad")
    when = f", at steps {min(steps):,} to {max(steps):,}" if steps else ""
    measured = (
        f"With the triad, ‖w‖ passed {BAIRD_BOUND:,.0f} on {triad} of {n} seeds{when}. With "
        f"one leg removed, {removed} of {3 * n} runs did; their largest ‖w‖ was {largest:,.1f}."
    )
    why = (
        "Under b every state is updated equally often, and an upper state's update counts only "
        "after solid (ρ = 7), towards γ·v̂(7). Raising v̂(i) = 2w_i + w_8 raises w_8, and with "
        "it v̂(7) = w_7 + 2w_8, the value every counted target bootstraps from: the targets "
        "move up with the estimates. State 7's own update, whose target γ·v̂(7) is only 1 % "
        "below v̂(7), pulls back too weakly. On-policy, the values that targets bootstrap from "
        "are updated as often as they are used (here only state 7 is, towards a target below "
        "it); without bootstrapping the targets do not move with w; with a table raising one "
        "value moves no other. Each removal leaves an expected update with no eigenvalue of "
        "negative real part."
    )
    rows = tuple(
        {"run": BAIRD_VARIANTS[v], "seeds diverged": f"{r.diverged} of {n}",
         "largest ‖w‖ kept": f"{r.norms.max():,.1f}"}
        for v, r in runs.items()
    )  # fmt: skip
    return Result(result, measured, why, rows)


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        key="dqn.aggregation",
        question=(
            f"Gradient Monte Carlo on the 1000-state walk with state aggregation into "
            f"{AGG_GROUPS[0]} groups or {AGG_GROUPS[1]}: which ends with the lower RMS error "
            f"after {AGG_EPISODES} episodes?"
        ),
        outcomes=(
            f"{AGG_GROUPS[0]} groups: each weight learns from more visits",
            f"{AGG_GROUPS[1]} groups: finer features fit the values better",
            f"About the same (within {SAME:g})",
        ),
        settings=(
            f"gradient Monte Carlo from w = 0, α = {AGG_ALPHA:g}, {AGG_EPISODES} episodes; "
            f"{AGG_RUNS} runs (seeds 0..{AGG_RUNS - 1}), the same episodes for both; RMS "
            "error weighted by the on-policy distribution μ, averaged over the runs"
        ),
        run=run_aggregation,
        expected=0,
        seconds=3,
    ),
    Experiment(
        key="dqn.baird",
        question=(
            "What happens to the weights of off-policy semi-gradient TD(0) on Baird's "
            "counterexample, and when one leg of the triad is removed?"
        ),
        outcomes=(
            "They stay bounded in every run, triad or not",
            "They diverge with the triad on some seeds only",
            "They diverge with the triad on every seed, and stay bounded with any one leg removed",
            "They diverge with a leg removed too",
        ),
        settings=(
            f"Baird's counterexample (γ = 0.99, w from (1, 1, 1, 1, 1, 1, 10, 1)), "
            f"α = {BAIRD_ALPHA:g}, {BAIRD_STEPS:,} steps; the triad, then on-policy, no "
            f"bootstrapping and a table; seeds {BAIRD_SEEDS[0]}–{BAIRD_SEEDS[-1]}; diverged "
            f"when ‖w‖ passes {BAIRD_BOUND:,.0f}"
        ),
        run=run_baird,
        expected=2,
        seconds=2,
    ),
    Experiment(
        key="dqn.no_target",
        question="What happens to DQN without a target network (y computed with θ itself)?",
        outcomes=(
            "It still solves Pendulum on every seed, about as fast",
            "It solves on some seeds only, or much more slowly",
            f"It solves on no seed within {STEPS:,} steps",
        ),
        settings=_settings("the same DQN without its target network"),
        run=run_no_target,
        expected=2,
        seconds=30,
        seeds=SEEDS,
    ),
    Experiment(
        key="dqn.no_replay",
        question="What happens to DQN without its replay buffer (learning from each step as "
        "it comes)?",
        outcomes=(
            "It still solves Pendulum on every seed, about as fast",
            "It solves on some seeds only, or much more slowly",
            f"It solves on no seed within {STEPS:,} steps",
        ),
        settings=_settings("the same DQN without replay (a batch of one, learning from step 1)"),
        run=run_no_replay,
        expected=2,
        seconds=30,
        seeds=SEEDS,
    ),
)
