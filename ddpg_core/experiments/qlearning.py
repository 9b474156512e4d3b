"""Guided experiments of lesson 5: SARSA beside Q-learning on the cliff, then tabular
Q-learning on the binned pendulum.

``q.cliff`` plays Sutton and Barto's cliff walking (example 6.6) with both learners on
seeds 0 to CLIFF_RUNS - 1, in about a second. The pendulum's experiments each train the
lesson's default table (21 x 21 cells, 5 torques, alpha = 0.2, gamma = 0.98) beside one
change, on seeds 0-2, for 40,000 steps: far too few to swing up (that takes 150,000 or
more), but enough to see what the change does early on.
"""

from __future__ import annotations

from collections.abc import Sequence

from ddpg_core.experiments import Experiment, Progress, Result
from ddpg_core.experiments.arms import Arm, SeedRun, train_arms
from ddpg_core.experiments.dp import crossing_row
from ddpg_core.tabular.control import ControlConfig, TDControl, cliff_world, side_by_side

ENV_ID = "Pendulum-v1"
SEEDS = (0, 1, 2)
STEPS = 40_000
CLOSE = 0.30  # values within 30 % of the returns count as right
MARGIN = 50.0  # best returns closer than this count as about the same


def _train(arms: Sequence[Arm], progress: Progress, eval_every: int) -> dict[str, list[SeedRun]]:
    """Every arm on every seed for STEPS steps, evaluated on 5 starts every ``eval_every``."""
    return train_arms(arms, SEEDS, STEPS, progress, eval_every=eval_every, eval_episodes=5)


def _arm(label: str, **changes) -> Arm:
    return Arm(label, "qlearning", changes, env_id=ENV_ID)


def _gap(run: SeedRun) -> float:
    """How far the table's Q is from the discounted return, relative to that return."""
    last = run.last_eval
    return abs(last["q_pred"] - last["mc_return"]) / max(abs(last["mc_return"]), 1e-9)


def _n(x: float) -> str:
    """A whole number with a thousands comma and a true minus sign."""
    return f"{x:,.0f}".replace("-", "−")


def _values(label: str, runs: list[SeedRun]) -> str:
    pairs = ", ".join(
        f"{_n(r.last_eval['q_pred'])} vs {_n(r.last_eval['mc_return'])}" for r in runs
    )
    best = ", ".join(_n(r.best_return) for r in runs)
    return (
        f"{label}: Q vs return {pairs} (seeds {SEEDS[0]}–{SEEDS[-1]}: off by "
        f"{min(map(_gap, runs)):.0%} to {max(map(_gap, runs)):.0%}); "
        f"best greedy returns {best}."
    )


# ------------------------------------------------------------------- gamma = 0.5
LONG, SHORT = "γ = 0.98 (default)", "γ = 0.5"


def run_gamma(progress: Progress) -> Result:
    runs = _train([_arm(LONG), _arm(SHORT, gamma=0.5)], progress, eval_every=10_000)
    short, long = runs[SHORT], runs[LONG]
    right = all(_gap(r) <= CLOSE for r in short)
    swings = any(r.best_return >= -200.0 for r in short)
    outcome = 0 if not right else (1 if swings else 2)
    measured = (
        f"After {STEPS:,} steps, the table's Q(s, a) along the 5 greedy evaluation episodes "
        "against the discounted return of those episodes (where the time limit cut them, "
        "completed with the table's own value of the last state, as its target is):  \n"
        f"{_values(SHORT, short)}  \n{_values(LONG, long)}"
    )
    why = (
        "With γ = 0.5 a return looks about 1/(1−γ) = 2 steps ahead, so each value depends on "
        "the next few rewards only and the table learns it within a few visits per cell. But "
        "swinging up means pushing away now to stand upright some 50 steps later, and a "
        "2-step goal never sees that pay off: the greedy policy of these values just keeps "
        "the next cost small (in a longer run we measured, seed 0, 300,000 steps, γ = 0.5 "
        "never got above −1,036). With γ = 0.98 the values look about 50 steps ahead, and since "
        "each update carries information one step back they are still far too optimistic "
        "(the table starts at 0, at or above every true value): that table needs hundreds of "
        "thousands of steps, but it is the one that can learn to swing up."
    )
    rows = tuple(
        {
            "variant": label,
            "seed": r.seed,
            "Q predicted": round(r.last_eval["q_pred"], 1),
            "discounted return": round(r.last_eval["mc_return"], 1),
            "best greedy return": round(r.best_return),
        }
        for label, runs_of_arm in ((SHORT, short), (LONG, long))
        for r in runs_of_arm
    )
    return Result(outcome, measured, why, rows)


# --------------------------------------------------------------------- alpha = 1
SLOW, FULL = "α = 0.2 (default)", "α = 1"


def run_alpha_one(progress: Progress) -> Result:
    runs = _train([_arm(SLOW), _arm(FULL, alpha=1.0)], progress, eval_every=5_000)
    slow, full = [r.best_return for r in runs[SLOW]], [r.best_return for r in runs[FULL]]
    ahead = [f - s for f, s in zip(full, slow, strict=True)]
    if all(d > MARGIN for d in ahead):
        outcome = 0
    elif all(d < -MARGIN for d in ahead):
        outcome = 2
    else:
        outcome = 1
    measured = (
        f"Best mean greedy return within {STEPS:,} steps (evaluated every 5,000), seeds "
        f"{SEEDS[0]}–{SEEDS[-1]}:  \n"
        f"{SLOW}: {', '.join(map(_n, slow))}  \n"
        f"{FULL}: {', '.join(map(_n, full))}"
    )
    why = (
        "With α = 1 an update replaces Q(s, a) by its target: the table's optimistic zeros "
        "are gone after one visit, and what it knows travels back one step per visit. With "
        "α = 0.2 an entry needs about 10 visits to move 90 % of the way (0.8¹⁰ ≈ 0.11), so "
        "early on α = 1 is quicker. The price comes later: a cell holds many pendulums, so "
        "the targets of one (cell, torque) are noisy, and α = 1 keeps only the last of them "
        "where α = 0.2 averages the last few. In a longer run we measured (seed 0, 300,000 "
        "steps) α = 1 reached −396 at 80,000 steps and then stayed between −430 and −1,110, "
        "while α = 0.2 reached −154 by 270,000: try it in the trainer above."
    )
    rows = tuple(
        {"seed": seed, SLOW: round(s), FULL: round(f)}
        for seed, s, f in zip(SEEDS, slow, full, strict=True)
    )
    return Result(outcome, measured, why, rows)


# ------------------------------------------------------------- SARSA on the cliff
CLIFF_RUNS, CLIFF_EPISODES = 10, 500
SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
CLIFF_CONFIG = ControlConfig(alpha=0.5, epsilon=0.1, gamma=1.0, runs=CLIFF_RUNS, max_steps=500)
CLIFF_SEEDS = tuple(range(CLIFF_RUNS))


def _paths(learner: TDControl) -> dict[str, int]:
    """How many runs' greedy paths cross beside the pits, farther away, or reach no goal."""
    world = learner.world
    pit_row = len(world.rows) - 1
    rows = [crossing_row(world, learner.greedy_actions(k)) for k in range(CLIFF_RUNS)]
    return {"beside": sum(r == pit_row - 1 for r in rows),
            "away": sum(r is not None and r < pit_row - 1 for r in rows),
            "none": sum(r is None for r in rows)}  # fmt: skip


def _n1(x: float) -> str:
    """One decimal and a true minus sign."""
    return f"{x:.1f}".replace("-", "−")


def run_cliff(progress: Progress, seeds: Sequence[int] = CLIFF_SEEDS) -> Result:
    """Both learners on ``seeds`` (CLIFF_RUNS consecutive ones: run k on seed seeds[0] + k)."""
    if list(seeds) != list(range(seeds[0], seeds[0] + CLIFF_RUNS)):
        raise ValueError(f"q.cliff runs on {CLIFF_RUNS} consecutive seeds; got {seeds}")
    learners = side_by_side(cliff_world(), CLIFF_CONFIG, seed=seeds[0])
    for i, learner in enumerate(learners.values()):
        progress(i / len(learners), f"{learner.name}: {CLIFF_EPISODES} episodes")
        if learner.run(CLIFF_EPISODES) < CLIFF_EPISODES:
            raise RuntimeError(f"q.cliff: {CLIFF_EPISODES} episodes exceed one call's bound")
    progress(1.0, "done")
    sarsa, q = learners["SARSA"], learners["Q-learning"]
    paths = {name: _paths(learner) for name, learner in learners.items()}
    mean = {name: float(learner.returns.mean()) for name, learner in learners.items()}
    half = CLIFF_RUNS / 2
    if paths[q.name]["beside"] <= half:
        outcome = 3
    elif paths[sarsa.name]["away"] <= half:
        outcome = 0
    else:
        outcome = 1 if mean[sarsa.name] > mean[q.name] else 2
    measured = "  \n".join(
        f"{name}: greedy path beside the cliff in {p['beside']} of {CLIFF_RUNS} runs, farther "
        f"away in {p['away']}, reaching no goal in {p['none']}; mean sum of rewards per "
        f"episode {_n1(mean[name])}, episodes ending in the cliff "
        f"{learners[name].fell.mean():.0%}"
        for name, p in paths.items()
    )
    edge, down = sum(k == "pit" for k in q.world.kinds), CLIFF_CONFIG.epsilon / 4
    fall = 1 - (1 - down) ** edge
    why = (
        "Q-learning's target takes max over the next actions: it learns the values of the "
        "greedy policy, for which the edge of the cliff is safe, so its greedy path is the "
        "shortest one, right beside it. But it still acts ε-greedily: on each of the "
        f"{edge} cells above the cliff the random action is a step down with probability "
        f"ε/4 = {down:.1%}, so an episode along the edge falls with probability about "
        f"1 − (1 − ε/4){str(edge).translate(SUPERSCRIPTS)} = {fall:.0%}, and that costs it "
        "reward while it learns. SARSA's target uses the action the ε-greedy behaviour "
        "really takes next, so its values count those random steps, and the cells beside "
        "the cliff look worse than they do to Q-learning: it learns a path a row or more "
        "away, longer but seldom a fall, and earns more per episode while ε stays at "
        f"{CLIFF_CONFIG.epsilon:g}. Where a greedy path reaches no goal, it stops at a bump: "
        "an action the run seldom takes there (up, into the top edge) has had few updates, "
        "and its value is still better than staying put really is. With ε decreasing "
        "toward 0 both would come to the shortest path (Sutton and Barto, example 6.6)."
    )
    rows = tuple(
        {"learner": name, **{f"greedy path {k}": v for k, v in p.items()},
         "mean sum of rewards": round(mean[name], 1),
         f"mean of the last {CLIFF_EPISODES // 5}": round(
             float(learners[name].returns[-CLIFF_EPISODES // 5 :].mean()), 1),
         "episodes in the cliff": f"{learners[name].fell.mean():.1%}"}
        for name, p in paths.items()
    )  # fmt: skip
    return Result(outcome, measured, why, rows)


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        key="q.cliff",
        question="On the cliff with ε = 0.1, which path does each learner's greedy policy "
        "take, and which earns more per episode while learning?",
        outcomes=(
            "Both learn the shortest path, right beside the cliff",
            "Q-learning's path runs beside the cliff and SARSA's keeps away; SARSA earns more "
            "per episode",
            "Q-learning's path runs beside the cliff and SARSA's keeps away; Q-learning earns "
            "more per episode too",
            "Neither runs beside the cliff: both learn the safe path",
        ),
        settings=(
            f"SARSA beside Q-learning on the 4 × 12 cliff (Sutton and Barto's example 6.6; "
            f"here the cliff ends the episode), ε = {CLIFF_CONFIG.epsilon:g}, "
            f"α = {CLIFF_CONFIG.alpha:g}, γ = {CLIFF_CONFIG.gamma:g}, {CLIFF_EPISODES} episodes "
            f"of at most {CLIFF_CONFIG.max_steps} steps, runs on seeds 0–{CLIFF_RUNS - 1}; a "
            "path counts as the learners' when it is that of more than half the runs; the "
            "sum of rewards is averaged over every episode and run"
        ),
        run=run_cliff,
        expected=1,
        seconds=2,
        seeds=CLIFF_SEEDS,
    ),
    Experiment(
        key="q.gamma",
        question="What does a short-sighted table (γ = 0.5) learn in 40,000 steps?",
        outcomes=(
            "Its values are still far from the real returns, like those of γ = 0.98",
            "Its values match the real returns, and its greedy policy swings the pendulum up",
            "Its values match the real returns, yet its greedy policy does not swing up",
        ),
        settings=(
            f"the default table (21 × 21 cells, 5 torques, α = 0.2) with γ = 0.98 beside "
            f"γ = 0.5, seeds {SEEDS[0]}–{SEEDS[-1]}, {STEPS:,} steps each; values count as "
            f"matching within {CLOSE:.0%} of the discounted return; swinging up = a mean "
            "greedy return of −200 or better at an evaluation"
        ),
        run=run_gamma,
        expected=2,
        seconds=20,
    ),
    Experiment(
        key="q.alpha_one",
        question="With α = 1 (each update overwrites the entry with its target), does the "
        "table learn faster or slower at first?",
        outcomes=(
            "Faster: a better best return than α = 0.2 on every seed",
            "About the same",
            "Slower: a worse best return than α = 0.2 on every seed",
        ),
        settings=(
            f"the default table (21 × 21 cells, 5 torques, γ = 0.98) with α = 0.2 beside "
            f"α = 1, seeds {SEEDS[0]}–{SEEDS[-1]}, {STEPS:,} steps each, the best mean greedy "
            f"return of 5 fixed starts every 5,000 steps (within {MARGIN:.0f} counts as the same)"
        ),
        run=run_alpha_one,
        expected=0,
        seconds=20,
    ),
)
