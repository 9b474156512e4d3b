"""Guided experiments of lesson 9, DDPG: what each of its pieces is for.

Every experiment trains the fast preset on Pendulum-v1 over seeds 0-9, the default beside
the change (or changes), each arm's ten seeds as one batch of the batched engine
(``arms.ArmBatch``), for the whole budget of 6,000 steps, evaluating every 500 steps on 5
fixed starts. Runs do not stop at their first solve (mean greedy return >= -200), so a
run that solves and then loses it shows (``arms.sweep``): the measured text says, per
arm, how many seeds solved, how many of the evaluations after each first solve stayed
solved, and the IQM of the last evaluation with its interval; the table has every seed.
The outcome is read from the first solves: every seed solved about as fast as the
default, some or much slower, or none (``arms.outcome``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ddpg_core.agents import get_algo
from ddpg_core.experiments import Experiment, Progress, Result
from ddpg_core.experiments.arms import Arm, SeedRun, outcome, sweep

SEEDS = tuple(range(10))  # one batch per arm: ten seeds cost little more than three
STEPS = 6_000
FAST = get_algo("ddpg").config()  # the fast preset, the lesson's default
DEFAULT = Arm(f"DDPG (fast preset, τ = {FAST.tau:g})", "ddpg")
OUTCOMES = (
    "It still solves Pendulum on every seed, about as fast",
    "It solves on some seeds only, or much more slowly",
    f"It solves on no seed within {STEPS:,} steps",
)
COPY_EVERY = (round(1 / FAST.tau), 100, 500)  # C: the first matches the default's 1/τ
HARD_COPIES = tuple(Arm(f"copied every C = {c} updates", "ddpg", dict(target_copy_every=c))
                    for c in COPY_EVERY)  # fmt: skip
HARD_COPY_OUTCOMES = (
    "Every C does as well as blending in: every seed solves, about as fast",
    f"Copies every {COPY_EVERY[0]} or {COPY_EVERY[1]} updates do as well; every "
    f"{COPY_EVERY[2]} falls short on some seeds or all",
    f"C = {COPY_EVERY[0]} does as well, but already C = {COPY_EVERY[1]} falls short",
    f"Even C = {COPY_EVERY[0]} falls short of blending in",
)


def settings() -> str:
    return (
        f"the fast preset on Pendulum-v1 beside the change, seeds {SEEDS[0]}–{SEEDS[-1]}, "
        f"{STEPS:,} steps each (no stop at the first solve), greedy evaluation every 500 steps"
    )


def against_default(change: Arm, why: str) -> Callable[..., Result]:
    """A run(progress, seeds) that trains the default and ``change`` and explains the outcome."""

    def run(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
        found = sweep(DEFAULT, (change,), seeds, STEPS, progress)
        runs = found.runs
        return Result(outcome(runs[DEFAULT.label], runs[change.label], STEPS), found.measured,
                      why, found.rows)  # fmt: skip

    return run


def copy_outcome(base: Sequence[SeedRun], copies: Sequence[Sequence[SeedRun]]) -> int:
    """Which copy periods did as well as the soft update (``arms.outcome`` 0), as
    ``HARD_COPY_OUTCOMES``: all; the two shorter, not the longest; the shortest, not the
    middle one (whatever the longest did); not even the shortest."""
    fine = [outcome(base, runs, STEPS) == 0 for runs in copies]
    if all(fine):
        return 0
    return 3 if not fine[0] else 2 if not fine[1] else 1


def run_hard_copies(progress: Progress, seeds: Sequence[int] = SEEDS) -> Result:
    found = sweep(DEFAULT, HARD_COPIES, seeds, STEPS, progress)
    copies = [found.runs[arm.label] for arm in HARD_COPIES]
    return Result(copy_outcome(found.runs[DEFAULT.label], copies), found.measured,
                  HARD_COPY_WHY, found.rows)  # fmt: skip


C0, C1, C2 = COPY_EVERY
DQN = get_algo("dqn").config()  # lesson 6's default, for the comparison in the text
COPIES = (STEPS - FAST.learning_starts) * FAST.updates_per_step // C2
HARD_COPY_WHY = (
    "Between two copies the target networks stand still: the critic fits one fixed target "
    "for C updates, then the target jumps to it. What the critic has learned reaches its "
    "targets once per copy, so the copy period sets how closely the targets follow, as "
    f"1/τ does for the soft update. τ = {FAST.tau:g} blends in {FAST.tau:.0%} of the online "
    f"weights at each update, so the targets remember about the last 1/τ ≈ {C0} updates "
    f"and trail the online networks by (1 − τ)/τ ≈ {(1 - FAST.tau) / FAST.tau:.0f} on "
    "average; a copy every C updates trails by 0 to C − 1, (C − 1)/2 on average: "
    f"{(C0 - 1) / 2:.0f} for C = {C0}, {(C1 - 1) / 2:.0f} for C = {C1}. Both follow closely "
    f"enough for Pendulum's fast preset; every {C2} leaves the critic fitting a stale "
    "target for long stretches while the actor climbs it at every update, and "
    f"{STEPS:,} steps hold only {COPIES} such copies. So the hard copy is not what hurts: "
    f"its period is. Lesson 6's DQN copies every {DQN.target_update_every} steps and still "
    f"learns Pendulum's {DQN.n_action_bins} torques, with no actor climbing its critic. "
    "Try other C in the sidebar."
)


def experiment(
    key: str,
    question: str,
    change: Arm,
    expected: int,
    why: str,
    seconds: float = 50,  # bench/experiment_time.py: from a fresh server, with the default arm
) -> Experiment:
    return Experiment(
        key=f"ddpg.{key}", question=question, outcomes=OUTCOMES,
        settings=f"{change.label}: {settings()}", run=against_default(change, why),
        expected=expected, seconds=seconds, seeds=SEEDS,
    )  # fmt: skip


EXPERIMENTS: tuple[Experiment, ...] = (
    experiment(
        "tau_one",
        "What happens to DDPG if its targets are the online networks (τ = 1)?",
        Arm("τ = 1", "ddpg", dict(tau=1.0)),
        expected=1,
        why="With τ = 1 the targets are copied from the online networks after every update, "
        "so the regression target y = r + γ Q′(s′, μ′(s′)) moves with every step the "
        "critic takes: the critic chases its own prediction, its errors feed its targets, "
        f"and the actor climbs a critic that is wrong. The default τ = {FAST.tau:g} lets the "
        f"targets trail by about 1/τ ≈ {C0} updates, which keeps y nearly still while Q fits "
        "it. (The source report's section 5 writes the target with the online Q and μ: "
        "this is that version.) It is not always fatal, only unreliable: a few seeds scrape "
        "past −200 late, and may lose it at the next evaluation, the others stay well short "
        "of it, and which ones do is down to the seed (near the line, even to the CPU's "
        "rounding).",
    ),
    Experiment(
        key="ddpg.hard_copy",
        question="What if DDPG copies its targets every C updates instead of blending them in "
        f"a little at every step (the report's closing paragraph of section 5)? C = {C0} is "
        f"τ = {FAST.tau:g}'s time constant (1/τ ≈ {C0} updates); {C1} and {C2} copy more "
        "rarely.",
        outcomes=HARD_COPY_OUTCOMES,
        settings=f"copies every C = {', '.join(map(str, COPY_EVERY))} updates: {settings()}",
        run=run_hard_copies,
        expected=1,
        seconds=75,
        seeds=SEEDS,
    ),
    experiment(
        "no_noise",
        "What happens to DDPG with no exploration noise at all (σ = 0)?",
        Arm("σ = 0 (no exploration noise)", "ddpg", dict(sigma=0.0)),
        expected=0,
        why="It still learns: on Pendulum every episode starts from a random angle and "
        "speed, and the first 500 steps are random actions, so the buffer sees most of "
        "the state space without any noise (exploring starts). The greedy actor's own "
        "changes between updates vary its behaviour too. On tasks that start from one "
        "state, or need a specific sequence of actions to find any reward, no noise "
        "means no exploration.",
        seconds=35,
    ),
    experiment(
        "no_replay",
        "What happens to DDPG without its replay buffer (each update learns from the "
        "transition just seen)?",
        Arm("no replay (a batch of one, the last step)", "ddpg", dict(replay=False)),
        expected=2,
        why="Without replay each update sees one transition, and consecutive transitions "
        "are nearly the same state: the critic fits the last few steps and forgets the "
        "rest, and its gradient is the noise of a single sample instead of the mean over "
        "128. Replay mixes old and new experience into uncorrelated minibatches, which is "
        "what regression needs, and reuses each transition many times. (Replay is "
        "allowed because DDPG is off-policy: its critic's target does not depend on the "
        "policy that collected the data.)",
    ),
)
