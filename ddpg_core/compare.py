"""Compare variants of DDPG over many seeds at once: ``python -m ddpg_core compare``.

One run is an anecdote: the same settings can solve with one seed and fail with another
(Henderson et al., 2018, "Deep Reinforcement Learning that Matters"). A comparison trains
every variant with seeds 0 .. K-1 (``@N`` after a variant: N .. N+K-1) and reports, per
variant, how many seeds solved the task, the median step at which they did, the IQM of the
last returns with its interval, and every evaluation::

    comparison = Comparison(ComparisonSpec("Pendulum-v1", ("ddpg", "tau=1"), seeds=5))
    while not comparison.finished:          # spec.steps: 6,000 by default
        comparison.advance(250)            # every agent, 250 env steps further
    result = comparison.result()            # the JSON that the CLI writes

In the app, the comparison is a job of a worker process (``ddpg_core.serve.pool``): the worker
calls ``run(budget_s)`` chunk after chunk, and the page keeps a ``ComparisonView`` (a Comparison's
data without its engines) brought up to date by ``snapshot`` and ``apply``.

The agents train in the batched engine (``ddpg_core.batched``): agents that share network
sizes, learning rates and the other shared knobs (``batched.SHARED``) form batches of at
most ``MAX_BATCH``; a variant with batch normalisation (``batch_norm=True``) runs as single
Trainers, one seed after another.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from dataclasses import dataclass
from typing import Any, ClassVar

from ddpg_core.agents import get_algo
from ddpg_core.agents.ddpg import DDPGConfig, preset_for
from ddpg_core.batched import MAX_BATCH, BatchedDDPG, batch_key, stacks
from ddpg_core.config import ConfigError, parse_overrides, to_dict
from ddpg_core.evaluation import first_solved, solve_threshold
from ddpg_core.serve.limits import check_comparison
from ddpg_core.stats import improvement_estimate, iqm_estimate
from ddpg_core.trainer import Trainer

#: name -> (what it is, its changes to the environment's preset, or a preset's name).
#: "{preset}" in the text is that preset's name (``preset_for``: fast, or cart on the
#: cart-poles).
NAMED: dict[str, tuple[str, dict[str, Any] | str]] = {
    "ddpg": ("DDPG, the {preset} preset", {}),
    "online-targets": ("targets are the online networks", {"target_networks": False}),
    "hard-copy": (
        "hard copy of the targets every C updates (C = 100 unless set)",
        {"target_copy_every": 100},
    ),
    "tau-1": ("τ = 1", {"tau": 1.0}),
    "no-replay": ("no replay: learn from the last transition", {"replay": False}),
    "small-replay": ("replay of only 1,000 transitions", {"buffer_size": 1_000}),
    "ou": (
        "Ornstein-Uhlenbeck noise at the {preset} preset's σ (θ = 0.15: a spread of about "
        "1.9 σ, against the Gaussian's σ)",
        {"noise": "ou"},
    ),
    "gaussian": (
        "Gaussian noise: the {preset} preset's own, the same as ddpg",
        {"noise": "gaussian"},
    ),
    "no-noise": ("no exploration noise after the random warm-up (σ = 0)", {"sigma": 0.0}),
    "gamma-0.9": ("γ = 0.9", {"gamma": 0.9}),
    "paper": ("the paper preset (400-300, τ = 0.001, OU noise, L2 on the critic)", "paper"),
}


def about(name: str, env_id: str) -> str:
    """What the named variant is, on ``env_id`` (whose preset it changes)."""
    return NAMED[name][0].format(preset=preset_for(env_id))


@dataclass(frozen=True)
class Variant:
    name: str
    config: DDPGConfig
    about: str = ""
    first_seed: int = 0  # its seeds are first_seed .. first_seed + seeds - 1

    def seed(self, k: int) -> int:
        """The seed of this variant's k-th run."""
        return self.first_seed + k


MAX_FIRST_SEED = 10_000


def variant(text: str, env_id: str = "Pendulum-v1") -> Variant:
    """A named variant (``NAMED``), or ``KEY=VALUE,...`` changes (as ``train --set`` takes
    them) to ``env_id``'s preset (``preset_for``); ``@N`` after either trains it on seeds
    from N on instead of 0 (``ddpg@5``: the same variant on other seeds, "A vs A"). Raises
    ConfigError with what is wrong."""
    text = text.strip()
    body, at, first = text.partition("@")
    if at:
        if not first.strip().isdigit() or not 0 <= int(first) <= MAX_FIRST_SEED:
            raise ConfigError(f"after @ comes the first seed, 0 to {MAX_FIRST_SEED:,}: {text!r}")
        found = variant(body, env_id)
        return Variant(text, found.config, f"{found.about}, on seeds from {int(first)}",
                       int(first))  # fmt: skip
    algo, base = get_algo("ddpg"), preset_for(env_id)
    if text in NAMED:
        changes = NAMED[text][1]
        config = algo.config(changes) if isinstance(changes, str) else algo.config(base, **changes)
        return Variant(text, config, about(text, env_id))
    if "=" not in text:
        raise ConfigError(
            f"unknown variant {text!r}: use one of {', '.join(NAMED)}, or KEY=VALUE,... changes"
        )
    changes = parse_overrides(algo.config_cls, [p for p in text.split(",") if p.strip()])
    return Variant(text, algo.config(base, **changes), f"changes to the {base} preset: {text}")


@dataclass(frozen=True)
class ComparisonSpec:
    """What to compare: variants (``variant`` texts) x seeds 0..seeds-1, for ``steps``."""

    LIVE: ClassVar[tuple[str, ...]] = ()  # any change is a new comparison
    env_id: str = "Pendulum-v1"
    variants: tuple[str, ...] = ("ddpg", "online-targets", "no-replay")
    seeds: int = 5
    steps: int = 6_000
    eval_every: int = 500
    eval_episodes: int = 10


Key = tuple[int, int]  # (variant index, seed)


def learner_limits(spec: ComparisonSpec) -> None:
    """Raise ``limits.LimitError`` unless a learner may run ``spec`` on the class server
    (the Compare lesson's check; the command line has none)."""
    configs = [variant(text, spec.env_id).config for text in spec.variants]
    check_comparison(
        [c for c in configs for _ in range(spec.seeds)], spec.env_id, spec.eval_episodes
    )


class ComparisonView:
    """What a comparison is to a page: its spec, every agent's evaluations, how far all have
    trained, and the results computed from them. The worker's ``Comparison`` is this and
    the engines that train; a page's view (``ddpg_core.serve.live_run``) is this alone."""

    def __init__(self, spec: ComparisonSpec) -> None:
        if not spec.variants:
            raise ConfigError("compare needs at least one variant")
        if not 1 <= spec.seeds <= 100:
            raise ConfigError(f"seeds must be 1 to 100; got {spec.seeds}")
        self.spec = spec
        self.variants = [variant(text, spec.env_id) for text in spec.variants]
        self.steps, self.wall_s = 0, 0.0
        self.evals: dict[Key, list[dict]] = {k: [] for k in self.keys()}
        self.diverged_at: dict[Key, int | None] = dict.fromkeys(self.keys())
        self.finished = False  # every agent trained and evaluated at spec.steps
        self._result: tuple[tuple, dict[str, Any]] | None = None  # the variants, and their inputs

    def keys(self) -> list[Key]:
        return [(v, seed) for v in range(len(self.variants)) for seed in range(self.spec.seeds)]

    def result(self) -> dict[str, Any]:
        """The comparison as JSON-ready data (the schema ``compare --out`` writes): each
        variant, and each later variant against the first (``against_first``). The
        variants are worked out again only when an evaluation or a divergence came in (a
        page redraws every second, and their intervals are bootstraps)."""
        token = (tuple(map(len, self.evals.values())), tuple(self.diverged_at.values()))
        if self._result is None or self._result[0] != token:
            variants = [self.variant_result(v) for v in range(len(self.variants))]
            self._result = token, {"variants": variants, "against_first": against_first(variants)}
        return {"env": self.spec.env_id, "steps": self.steps, "seeds": self.spec.seeds,
                "wall_s": self.wall_s, **self._result[1]}  # fmt: skip

    def variant_result(self, v: int) -> dict[str, Any]:
        """One variant: its config, every seed's evaluations and solve step, the summary."""
        runs = []
        for seed in range(self.spec.seeds):
            evals = self.evals[v, seed]
            solved = first_solved(evals, self.spec.env_id)
            runs.append({"seed": self.variants[v].seed(seed), "evals": evals,
                         "diverged_at": self.diverged_at[v, seed],
                         "solved_step": solved["step"] if solved else None})  # fmt: skip
        steps = [r["solved_step"] for r in runs if r["solved_step"] is not None]
        finals = [r["evals"][-1]["return_mean"] for r in runs if r["evals"]]
        var = self.variants[v]
        return {"name": var.name, "about": var.about, "config": to_dict(var.config),
                "runs": runs, "solved": len(steps),
                "median_solved_step": statistics.median(steps) if steps else None,
                "final_returns": finals,
                "final_return_iqm": iqm_estimate(finals).to_dict() if finals else None,
                "curve_iqm": curve_iqm(runs)}  # fmt: skip


class Comparison(ComparisonView):
    """Every variant x seed of ``spec``, trained together (a worker's job); the engines are
    built when training starts."""

    def __init__(self, spec: ComparisonSpec) -> None:
        super().__init__(spec)
        self._groups: list = []  # the batches built so far (one a unit of work: see run)
        self._to_build: list[list[Key]] | None = None  # the members of those still to build

    def advance(self, steps: int) -> None:
        """Train every agent ``steps`` env steps further (at most to ``spec.steps``)."""
        self._advance_to(min(self.steps + steps, self.spec.steps), math.inf)

    def run(self, budget_s: float) -> int:
        """Train for about ``budget_s`` seconds (a worker's chunk, ``ddpg_core.serve.pool``), the
        batches in step, ``CHUNK`` env steps at a time. The deadline is checked after each
        batch is built (the first calls build them, about 0.03 s an agent), and by every
        batch after each env step and each time step of its evaluation (a single Trainer:
        after its whole evaluation). The env steps done (1 if
        only building or evaluations were), 0 when finished."""
        deadline, before = time.perf_counter() + budget_s, self.steps
        while not self.finished:
            self._advance_to(min(self.steps + CHUNK, self.spec.steps), deadline)
            if time.perf_counter() >= deadline:
                break
        return 0 if self.finished else max(self.steps - before, 1)

    def pause(self) -> None:
        """Nothing to do at a pause: the batches go on where they stopped."""

    def _advance_to(self, target: int, deadline: float) -> None:
        """Every batch towards ``target`` env steps (each does at least one env step or
        evaluation, unless there already); ``steps`` is then what all have done."""
        began = time.perf_counter()
        if not self._built(deadline):
            self.wall_s += time.perf_counter() - began
            return
        for group in self._groups:
            if group.advance_to(target, deadline) and time.perf_counter() >= deadline:
                break
        for key, evals, diverged_at in (r for g in self._groups for r in g.agent_runs()):
            self.evals[key], self.diverged_at[key] = evals, diverged_at
        self.steps = min(group.steps for group in self._groups)
        evaluating = any(group.evaluating for group in self._groups)
        self.finished = self.steps >= self.spec.steps and not evaluating
        self.wall_s += time.perf_counter() - began

    def _built(self, deadline: float) -> bool:
        """Build the batches still to build, one at a time until ``deadline``; whether all
        are, with time left to train."""
        if self._to_build is None:
            self._to_build = member_groups(self.spec, self.variants)
        while self._to_build:
            self._groups.append(_group(self.spec, self.variants, self._to_build.pop(0)))
            if time.perf_counter() >= deadline:
                return False
        return True


def curve_iqm(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The learning curve's IQM over seeds: at each evaluation step, the IQM of the greedy
    returns of the seeds evaluated there, with its 95 % bootstrap interval (the
    uncertainty of that IQM, not the spread of the runs) and how many seeds it counts."""
    by_step: dict[int, list[float]] = {}
    for run in runs:
        for e in run["evals"]:
            by_step.setdefault(e["step"], []).append(e["return_mean"])
    return [{"step": step, "seeds": len(values), **iqm_estimate(values).to_dict()}
            for step, values in sorted(by_step.items())]  # fmt: skip


def against_first(variants: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each later variant against the first: the probability that a run of it ends (its
    last evaluation's greedy return) above a run of the first, with its interval."""
    first = variants[0]
    return [{"variant": v["name"], "first": first["name"],
             "p_above": improvement_estimate(v["final_returns"], first["final_returns"]).to_dict()}
            for v in variants[1:] if v["final_returns"] and first["final_returns"]]  # fmt: skip


CHUNK = 25  # env steps per advance inside a worker's chunk


def mark(comparison: ComparisonView) -> dict[str, Any]:
    """What a page's view of a comparison holds (``ddpg_core.serve.pool`` syncs)."""
    return {"steps": comparison.steps, "evals": {k: len(e) for k, e in comparison.evals.items()}}


def snapshot(comparison: Comparison, since: dict[str, Any]) -> dict[str, Any]:
    """What changed in ``comparison`` since a view's ``mark`` (the worker's side)."""
    return {"steps": comparison.steps, "wall_s": comparison.wall_s,
            "finished": comparison.finished, "diverged_at": comparison.diverged_at,
            "evals": {k: e[since["evals"][k]:] for k, e in comparison.evals.items()}}  # fmt: skip


def apply(view: ComparisonView, snap: dict[str, Any]) -> None:
    """Bring a page's view up to the worker's comparison."""
    view.steps, view.wall_s, view.finished = snap["steps"], snap["wall_s"], snap["finished"]
    view.diverged_at = dict(snap["diverged_at"])
    for key, new in snap["evals"].items():
        view.evals[key].extend(new)


class _Batch:
    """Agents that share a batch key, in one BatchedDDPG."""

    def __init__(self, members: list[Key], configs: list[DDPGConfig], seeds: list[int],
                 spec: ComparisonSpec) -> None:  # fmt: skip
        self.members = members
        self.engine = BatchedDDPG(configs, seeds, spec.env_id,
                                  eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                                  max_steps=spec.steps)  # fmt: skip

    @property
    def steps(self) -> int:
        return self.engine.steps

    @property
    def evaluating(self) -> bool:
        return self.engine.evaluating

    def advance_to(self, target: int, deadline: float) -> bool:
        """Towards ``target`` steps, until ``deadline``; whether there was anything to do."""
        if self.engine.steps >= target and not self.engine.evaluating:
            return False
        self.engine.run(target - self.engine.steps, deadline)
        return True

    def agent_runs(self):
        for member, run in zip(self.members, self.engine.runs, strict=True):
            yield member, run.evals, run.diverged_at


class _Singles:
    """Agents the engine cannot stack (batch normalisation): one Trainer each."""

    def __init__(self, members: list[Key], configs: list[DDPGConfig], seeds: list[int],
                 spec: ComparisonSpec) -> None:  # fmt: skip
        self.members = members
        self.trainers = [Trainer("ddpg", c, spec.env_id, seed, eval_every=spec.eval_every,
                                 eval_episodes=spec.eval_episodes)
                         for c, seed in zip(configs, seeds, strict=True)]  # fmt: skip
        self._through = 0  # the target step diverged trainers count as having reached

    @property
    def steps(self) -> int:
        """What every trainer has done (a diverged one counts as through)."""
        return min((t.steps for t in self.trainers if not t.diverged), default=self._through)

    evaluating = False  # a Trainer evaluates inside its env step

    def advance_to(self, target: int, deadline: float) -> bool:
        """Towards ``target`` steps, until ``deadline``; whether there was anything to do."""
        self._through = max(self._through, target)
        behind = [t for t in self.trainers if t.steps < target and not t.diverged]
        for trainer in behind:
            budget = None if deadline == math.inf else max(0.0, deadline - time.perf_counter())
            trainer.train(target, budget_s=budget)  # at least one step
            if time.perf_counter() >= deadline:
                break
        return bool(behind)

    def agent_runs(self):
        for member, t in zip(self.members, self.trainers, strict=True):
            yield member, t.history.evals, t.steps if t.diverged else None


def member_groups(spec: ComparisonSpec, variants: list[Variant]) -> list[list[Key]]:
    """The agents of each batch: those that share a batch key, ``MAX_BATCH`` at a time.
    The local engine and Ray train the same batches, so they give the same numbers."""
    by_key: dict[tuple, list[Key]] = {}
    for v, var in enumerate(variants):
        for seed in range(spec.seeds):
            by_key.setdefault(batch_key(var.config), []).append((v, seed))
    return [members[i : i + MAX_BATCH] for members in by_key.values()
            for i in range(0, len(members), MAX_BATCH)]  # fmt: skip


def _group(spec: ComparisonSpec, variants: list[Variant], members: list[Key]):
    """One batch (or single Trainers, for batch normalisation) for ``members``."""
    configs = [variants[v].config for v, _ in members]
    seeds = [variants[v].seed(k) for v, k in members]
    kind = _Batch if stacks(configs[0]) else _Singles
    return kind(members, configs, seeds, spec)


def train_batch(spec: ComparisonSpec, members: list[Key]) -> list[tuple[Key, list, int | None]]:
    """Train one batch of ``spec`` for all its steps: what a Ray task does."""
    group = _group(spec, [variant(text, spec.env_id) for text in spec.variants], members)
    group.advance_to(spec.steps, math.inf)
    return list(group.agent_runs())


def run_on_ray(spec: ComparisonSpec, address: str | None = None) -> Comparison:
    """The comparison with each batch a Ray task, on the cluster at ``address`` or on a
    local Ray (None). The tasks get this ``ddpg_core`` (``py_modules``); the cluster's
    Python needs the packages of requirements.txt. Same seeds, same numbers as locally."""
    try:
        import ray
    except ImportError:
        raise ConfigError("--ray needs Ray: pip install -r requirements-ray.txt") from None
    comparison = Comparison(spec)
    began = time.perf_counter()
    if not ray.is_initialized():
        package = os.path.dirname(os.path.abspath(__file__))
        ray.init(address=address, runtime_env={"py_modules": [package]},
                 include_dashboard=False, log_to_driver=False)  # fmt: skip
    task = ray.remote(train_batch)
    groups = member_groups(spec, comparison.variants)
    for rows in ray.get([task.remote(spec, members) for members in groups]):
        for key, evals, diverged_at in rows:
            comparison.evals[key], comparison.diverged_at[key] = evals, diverged_at
    comparison.steps, comparison.wall_s = spec.steps, time.perf_counter() - began
    comparison.finished = True
    return comparison


def summary_rows(result: dict[str, Any]) -> list[dict[str, Any]]:
    """One table row per variant: solved k of K, the median solve step of the seeds that
    solved, and the IQM of the seeds' last greedy returns with its 95 % interval."""
    solvable = solve_threshold(result["env"]) is not None
    rows = []
    for v in result["variants"]:
        median = v["median_solved_step"]
        rows.append({
            "variant": v["name"], "what it is": v["about"],
            "solved": f"{v['solved']} of {result['seeds']}" if solvable else "no solve line",
            "median solve step (solved seeds)": "–" if median is None else f"{median:,.0f}",
            "last return, IQM [95 % interval]": estimate_text(v["final_return_iqm"], ",.0f"),
            "diverged": sum(r["diverged_at"] is not None for r in v["runs"]),
        })  # fmt: skip
    return rows


def estimate_text(estimate: dict[str, Any] | None, fmt: str) -> str:
    """'−150 [−170 to −130]', '−150' (one seed: no interval) or '–' (nothing yet)."""
    if estimate is None:
        return "–"
    value = _num(estimate["value"], fmt)
    if estimate["low"] is None:
        return value
    return f"{value} [{_num(estimate['low'], fmt)} to {_num(estimate['high'], fmt)}]"


def _num(x: float, fmt: str) -> str:
    return format(x, fmt).replace("-", "−")


def sentence(v: dict[str, Any], base: dict[str, Any] | None, result: dict[str, Any]) -> str:
    """What one variant's measured numbers say, against the first variant (``base``)."""
    iqm = v["final_return_iqm"]
    last = (f"the IQM of its seeds' last greedy returns is {estimate_text(iqm, ',.0f')}"
            if iqm is not None else "it has no evaluation yet")  # fmt: skip
    if solve_threshold(result["env"]) is None:  # nothing counts as solved: only returns
        return f"**{v['name']}**: {last}."
    seeds, solved, median = result["seeds"], v["solved"], v["median_solved_step"]
    text = f"**{v['name']}** solved {solved} of {seeds} seeds within {result['steps']:,} steps"
    if median is not None:
        text += f" (median solve step {median:,.0f}, over the {solved} that solved)"
    if base is not None and base is not v:
        if solved != base["solved"]:
            text += f", against {base['solved']} of {seeds} for {base['name']}"
        elif median is not None and base["median_solved_step"] is not None:
            text += (f", against {base['median_solved_step']:,.0f} for {base['name']} "
                     "(evaluations every 500 steps)")  # fmt: skip
    return f"{text}; {last}."


def verdict(entry: dict[str, Any], seeds: int) -> str:
    """One ``against_first`` entry in words: P(above) with its interval, and whether these
    seeds tell the two variants apart (the interval leaves out 1/2)."""
    p = entry["p_above"]
    a, b = f"**{entry['variant']}**", f"**{entry['first']}**"
    said = f"A run of {a} ends above a run of {b} with probability {estimate_text(p, '.2f')}"
    if p["low"] is None:
        return f"{said}; one seed is too few to tell them apart."
    if p["low"] <= 0.5 <= p["high"]:
        return f"{said}: on {seeds} seeds we cannot tell them apart."
    side = "above" if p["low"] > 0.5 else "below"
    if p["value"] in (0.0, 1.0):
        return f"{said}: every run of {a} ended {side} every run of {b}, on {seeds} seeds."
    return f"{said}: {a} ends {side} {b} more often than not, on {seeds} seeds."


def seeds_to_separate(a: dict[str, Any] | None, b: dict[str, Any] | None,
                      seeds: int) -> int | None:  # fmt: skip
    """About how many seeds would keep the IQM intervals of ``a`` and ``b``, measured on
    ``seeds``, from overlapping: an interval narrows as 1/√seeds (the runs' spread stays),
    so ``seeds`` × (their half-widths together / the gap between the IQMs)², at least
    ``seeds``. ``seeds`` itself when they are apart already; None without two intervals or
    with equal IQMs (no number of seeds separates them)."""
    if a is None or b is None or a["low"] is None or b["low"] is None:
        return None
    if a["low"] > b["high"] or b["low"] > a["high"]:
        return seeds
    gap = abs(a["value"] - b["value"])
    halves = (a["high"] - a["low"] + b["high"] - b["low"]) / 2
    return max(seeds, math.ceil(seeds * (halves / gap) ** 2)) if gap > 0 else None


def identical_pairs(result: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Pairs of variants whose greedy returns were the same numbers for every seed, and why
    they must be: (name, name, reason)."""
    variants, out = result["variants"], []
    for i, a in enumerate(variants):
        for b in variants[i + 1 :]:
            curves = [[[e["return_mean"] for e in r["evals"]] for r in v["runs"]] for v in (a, b)]
            if curves[0] == curves[1] and any(curves[0]):  # every greedy return, one by one
                out.append((a["name"], b["name"], _why_identical(a["config"], b["config"])))
    return out


def _why_identical(a: dict[str, Any], b: dict[str, Any]) -> str:
    if a == b:
        return "They have the same settings, so they are the same computation."
    if all(_copies_every_update(c) for c in (a, b)):
        return (
            "Both compute every target from the online networks: τ = 1 (or a copy at every "
            "update) leaves the targets equal to the online networks whenever y is computed, "
            "and without target networks the online networks are used directly."
        )
    return "They differ only in settings these runs do not use (θ with Gaussian noise, say)."


def _copies_every_update(config: dict[str, Any]) -> bool:
    copy_every = config["target_copy_every"]
    return (
        not config["target_networks"]
        or copy_every == 1
        or (config["tau"] == 1.0 and not copy_every)
    )
