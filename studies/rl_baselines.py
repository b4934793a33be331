"""Side by side with deep RL: SAC and PPO (stable-baselines3) on the same arm (issue 21).

A robotics researcher's first question is "why not SAC or PPO?". This study trains, on the
same tasks, the same held-out placements and the same seeds:

- ``neurocausal``: the package's own agent, on its *rate* realisation (the numpy twin of the
  spiking circuits, sharing their weights; chosen here for speed), trained by its own loops:
  touch with `neurocausal.training.train_touch` (thesis §4.2.3), grasp with stage 1 (200
  touch events) then `neurocausal.training.train_grasp` with `studies/reach_to_grasp.py`'s
  `GRASP_PARAMS` and `F5_PARAMS` (§4.3; the thesis's cartesian frame since 2026-12-22, the
  hand's axes in the record of 2026-12-17). Neither side reads an oracle.
  Attempts count every reach of the world, stage 1 included for grasp;
- ``sac_goal``, ``ppo_goal``: one goal per attempt, the model's own setting (issue 21 (a)):
  `ReachEnv` with ``max_steps=1`` and the goal held for ``GOAL_CONTROL_STEPS`` control steps
  (2 s, the agent's `MoveParams.timeout`), so that the movement can finish; the observation
  is what the agent senses before moving (proprioception at rest and the tube's retinal
  centroid), the action is the goal motor state, the reward the graded outcome. A contextual
  bandit: the end of the attempt is a termination (`OneAttempt`), not a time-limit
  truncation that SB3 would bootstrap through;
- ``sac_closed``, ``ppo_closed``: the default multi-step `ReachEnv` (a new goal every 0.1 s,
  40 steps, 4 s), attempts = episodes; environment steps are reported too.

Tasks: ``touch`` (a hand touch of the tube anywhere in the full workspace; `ReachEnv` task
"touch", the criterion of `neurocausal.movement.move_until_touch`: a touch event on the
target by the hand, not an arm link) and ``grasp`` (a *stable* grasp of the tube: `ReachEnv`
task "outcome", the graded reward touch 0.25 < unstable 0.5 < stable 1.0 of thesis §4.1.2 /
§4.3.4, success = the lift test's stable grasp).

At every checkpoint of a grid of attempts (50, 70, 100, 150, 200, 300, 500, 700, 1000, ... up
to the budget; the x axis is logarithmic), each method is tested on the seed's held-out placements
(`neurocausal.training.sample_placements`: no exploration, no learning, deterministic
policy); a seed stops at the first checkpoint with >= 95 % (the issue's "or until 95 %"),
its last test then standing for the later checkpoints. Success rates are pooled over seeds
with Wilson intervals (`neurocausal.stats.wilson_ci`).

Hyper-parameters: stable-baselines3's defaults (``--hyper defaults``) and the one small
tuning pass per baseline (``--tune``, development seeds 0-4 only; the variants are in
`VARIANTS`, the chosen ones in `TUNED`, the record in docs/notes/2026-12-17-rl-baselines.md).
Report seeds are 100-104 (the default ``--seed0``). Everything runs in one process on one
thread (``torch.set_num_threads(1)``).

    python studies/rl_baselines.py --quick --out /tmp/q          # smoke run, < 2 minutes
    python studies/rl_baselines.py --seeds 5 --budget 50000      # the issue's study (hours here)
    python studies/rl_baselines.py --tune --seed0 0 --seeds 2 --budget 1000 --tasks touch
    # what docs/results/rl_baselines/ holds: one seed per process, then pooled
    python studies/rl_baselines.py --seed0 100 --seeds 1 --out /tmp/s100 \
        --budget-of sac_goal=2000,ppo_goal=30000,sac_closed=100,ppo_closed=1000
    python studies/rl_baselines.py --merge /tmp/s100/rl_baselines.json /tmp/s101/rl_baselines.json --out OUT

Needs the ``[baselines]`` extra (stable-baselines3 and a CPU torch); the package does not.
"""
from __future__ import annotations

import copy
import math
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402

from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import wilson_ci  # noqa: E402

NAME = "rl_baselines"
METHODS = ("neurocausal", "sac_goal", "ppo_goal", "sac_closed", "ppo_closed")
BASELINES = METHODS[1:]
TASKS = ("touch", "grasp")
REPORT_SEED0 = 100          # report seeds 100-104; development (tuning) seeds are 0-4
DEV_SEEDS = range(0, 5)
TARGET = 0.95
GOAL_CONTROL_STEPS = 100    # 100 x 0.02 s = 2 s: one goal held as long as the agent's reach
TEST_SEED_BASE = 10_000     # test trial i resets its world with seed TEST_SEED_BASE + i
THESIS = {
    "touch": {"success_rate": 0.80, "label": "thesis 80 % (table 4.1, 200 touches)",
              "source": "thesis table 4.1 (section 4.2.4)"},
    "grasp": {"success_rate": 0.25, "label": "thesis 25 % (table 4.2, random regime)",
              "source": "thesis table 4.2 (section 4.3.4)"},
    "issue_anchors": "TD3 on MuJoCo Reacher: 'solved' at a median of ~85k steps (~1,700 episodes) per seed; "
                     "SAC/TD3 ~300k steps on Reacher-like tasks (issue 21, other arms)",
}

# The tuning pass (one per baseline, development seeds only): name -> SB3 keyword arguments.
# "defaults" is stable-baselines3's own configuration.
VARIANTS = {
    "sac": {
        "defaults": {},
        "lr1e-3": {"learning_rate": 1e-3},
        "net64": {"policy_kwargs": {"net_arch": [64, 64]}},
        "ent0.01": {"ent_coef": 0.01},
    },
    "ppo": {
        "defaults": {},
        "n256": {"n_steps": 256},
        "n256_lr1e-3": {"n_steps": 256, "learning_rate": 1e-3},
        "n256_ent0.01": {"n_steps": 256, "ent_coef": 0.01},
    },
}
# The variant each baseline runs with under --hyper tuned, chosen by the tuning pass on
# development seeds (touch; docs/results/rl_baselines/tuning_*/, numbers in
# docs/notes/2026-12-17-rl-baselines.md): the best final held-out success, ties broken by the
# mean over checkpoints.
TUNED = {"sac_goal": "ent0.01", "ppo_goal": "n256_lr1e-3", "sac_closed": "ent0.01", "ppo_closed": "n256_ent0.01"}


def _config(quick: bool, budget: int | None, budget_closed: int | None, budget_of: dict | None = None) -> dict:
    if quick:
        cfg = {"budget": 100, "budget_closed": 10, "first_checkpoint": 50, "test_trials": 5,
               "nc_touch_attempts": 100, "nc_stage1_touches": 20, "nc_grasp_attempts": 100}
    else:
        # the neurocausal budgets are its studies' own: reach_to_touch's max_attempts 4000
        # (it stops at 200 touches), reach_to_grasp's 200 touches + 1500 random-regime attempts
        cfg = {"budget": 50_000, "budget_closed": 50_000, "first_checkpoint": 50, "test_trials": 50,
               "nc_touch_attempts": 4000, "nc_stage1_touches": 200, "nc_grasp_attempts": 1500}
    if budget is not None:
        cfg["budget"] = int(budget)
    if budget_closed is not None:
        cfg["budget_closed"] = int(budget_closed)
    elif budget is not None:
        cfg["budget_closed"] = int(budget)
    cfg["budget_of"] = dict(budget_of or {})
    cfg["goal_control_steps"] = GOAL_CONTROL_STEPS
    return cfg


GRID = (1, 1.5, 2, 3, 5, 7)  # checkpoints per decade of attempts


def checkpoints(budget: int, first: int = 50) -> list:
    """The grid of attempt counts (`GRID` per decade: 50, 70, 100, 150, 200, 300, 500, ...)
    from ``first`` up to ``budget`` (which always ends it)."""
    out, dec = [], 10 ** int(math.floor(math.log10(max(first, 1))))
    while True:
        for m in GRID:
            c = int(round(m * dec))
            if first <= c < budget:
                out.append(c)
        if dec * 10 >= budget:
            break
        dec *= 10
    return sorted(set(out + [int(budget)]))


# ---------------------------------------------------------------------------- environments
def _gym_wrappers():
    import gymnasium

    from neurocausal.errors import PhysicsError

    class SafeStep(gymnasium.Wrapper):
        """A physics blow-up ends the attempt as a failure (reward 0) instead of crashing the
        learner; counted in ``physics_errors``."""

        def __init__(self, env):
            super().__init__(env)
            self.physics_errors = 0

        def reset(self, **kw):
            obs, info = self.env.reset(**kw)
            self._last = obs
            return obs, info

        def step(self, action):
            try:
                obs, r, te, tr, info = self.env.step(action)
            except PhysicsError:
                self.physics_errors += 1
                return self._last, 0.0, True, False, {"is_success": False, "physics_error": True}
            self._last = obs
            return obs, r, te, tr, info

    class OneAttempt(gymnasium.Wrapper):
        """One goal per attempt: the attempt's end is the episode's end (a termination), so
        that SB3 does not bootstrap the value of the post-movement observation through a
        time-limit truncation (a contextual bandit has no next state)."""

        def step(self, action):
            obs, r, te, tr, info = self.env.step(action)
            return obs, r, bool(te or tr), False, info

    return SafeStep, OneAttempt


def make_env(task: str, formulation: str):
    """The `ReachEnv` of a task ("touch" | "grasp") and formulation ("goal" | "closed"),
    actions rescaled to [-1, 1] (gymnasium's `RescaleAction`, SB3's recommendation)."""
    from gymnasium.wrappers import RescaleAction

    from neurocausal.worlds.gym import ReachEnv

    SafeStep, OneAttempt = _gym_wrappers()
    env_task = {"touch": "touch", "grasp": "outcome"}[task]
    if formulation == "goal":
        env = OneAttempt(SafeStep(ReachEnv(objects=("tube",), task=env_task, max_steps=1,
                                           control_steps=GOAL_CONTROL_STEPS)))
    elif formulation == "closed":
        env = SafeStep(ReachEnv(objects=("tube",), task=env_task))
    else:
        raise ParameterError("formulation", formulation, "'goal' or 'closed'")
    one = np.ones(env.action_space.shape, dtype=np.float32)
    return RescaleAction(env, -one, one)


def test_policy(model, env, placements) -> tuple[int, int]:
    """Test trials of an SB3 model (deterministic actions, no learning) at ``placements``:
    (successes, env steps)."""
    succ, steps = 0, 0
    for i, p in enumerate(placements):
        obs, _ = env.reset(seed=TEST_SEED_BASE + i, options={"placements": {"tube": (p["x"], p["y"])}})
        done, info = False, {}
        while not done:
            a, _ = model.predict(obs, deterministic=True)
            obs, _, te, tr, info = env.step(a)
            steps += 1
            done = te or tr
        succ += bool(info.get("is_success", False))
    return succ, steps


# ---------------------------------------------------------------------------- the methods
def _curve_point(curve, attempts, steps, succ, n, wall):
    lo, hi = wilson_ci(succ, n)
    curve["attempts"].append(int(attempts))
    curve["steps"].append(int(steps))
    curve["successes"].append(int(succ))
    curve["trials"].append(int(n))
    curve["success_rate"].append(succ / n)
    curve["wilson_low"].append(lo)
    curve["wilson_high"].append(hi)
    curve["wall_s"].append(round(wall, 3))


def _new_curve():
    return {k: [] for k in ("attempts", "steps", "successes", "trials", "success_rate", "wilson_low",
                            "wilson_high", "wall_s")}


def run_neurocausal(seed: int, task: str, cfg: dict, placements: list) -> dict:
    """The package's agent (rate realisation) trained by its own loops, tested at the grid's
    checkpoints; attempts are the world's reaches (stage 1 included for grasp)."""
    from neurocausal.training import evaluate_grasp, evaluate_touch, make_touch_agent, touch_world, train_grasp, \
        train_touch

    world = touch_world("tube")
    agent = make_touch_agent(seed, "rate", "numpy", joint_limits=world.geometry.limits)
    curve, t_train = _new_curve(), 0.0
    counters = ("attempts", "grasps", "stable_grasps", "physics_errors", "touch_events")

    def tested(learner, evaluate):
        # test trials advance the learners' counters and draw from their generators: keep the
        # training's, so that testing leaves the training run exactly as it was
        saved = [(o, {k: getattr(o, k) for k in counters if hasattr(o, k)}, copy.deepcopy(o.rng.bit_generator.state))
                 for o in {id(learner): learner, id(agent): agent}.values()]
        rows = evaluate(learner, placements, seed_base=TEST_SEED_BASE)
        for o, d, state in saved:
            for k, v in d.items():
                setattr(o, k, v)
            o.rng.bit_generator.state = state
        return sum(r["success"] for r in rows)

    n = len(placements)
    if task == "touch":
        for c in checkpoints(cfg["nc_touch_attempts"], cfg["first_checkpoint"]):
            t0 = time.perf_counter()
            train_touch(agent, touch_events=10 ** 6, seed=seed, world=world, max_attempts=c)
            t_train += time.perf_counter() - t0
            s = tested(agent, evaluate_touch)
            _curve_point(curve, agent.attempts, agent.attempts, s, n, t_train)
            if s / n >= TARGET:
                break
        extra = {"touch_events": agent.touch_events,
                 "training_successes_first_100": int(sum(agent.history["touched"][:100]))}
    else:
        from neurocausal.grasp import GraspLearner
        import reach_to_grasp as rg

        t0 = time.perf_counter()
        train_touch(agent, touch_events=cfg["nc_stage1_touches"], seed=seed, world=world,
                    max_attempts=20 * cfg["nc_stage1_touches"])
        n1 = agent.attempts
        learner = GraspLearner(agent, rg.GRASP_PARAMS, f5_params=rg.F5_PARAMS)
        t_train += time.perf_counter() - t0
        total = n1 + cfg["nc_grasp_attempts"]
        for c in [n1] + [c for c in checkpoints(total, cfg["first_checkpoint"]) if c > n1]:
            t0 = time.perf_counter()
            if c > n1:
                train_grasp(learner, attempts=c - n1, seed=seed, world=world)
            t_train += time.perf_counter() - t0
            s = tested(learner, evaluate_grasp)
            _curve_point(curve, n1 + learner.attempts, n1 + learner.attempts, s, n, t_train)
            if s / n >= TARGET:
                break
        extra = {"stage1_attempts": n1, "stage1_touch_events": agent.touch_events,
                 "grasp_attempts": learner.attempts, "stable_grasps_training": learner.stable_grasps}
    return {"curve": curve, "wall_s": round(t_train, 2), "physics_errors": agent.physics_errors, **extra}


def sb3_kwargs(method: str, hyper: str) -> tuple[str, dict]:
    """(variant name, SB3 keyword arguments) of a baseline under ``hyper``: "defaults",
    "tuned" (`TUNED`) or a variant name of `VARIANTS`."""
    family = method.split("_")[0]
    name = {"defaults": "defaults", "tuned": TUNED[method]}.get(hyper, hyper)
    if name not in VARIANTS[family]:
        raise ParameterError("hyper", hyper, f"'defaults', 'tuned' or one of {sorted(VARIANTS[family])}")
    return name, copy.deepcopy(VARIANTS[family][name])


def run_baseline(seed: int, task: str, method: str, cfg: dict, placements: list, hyper: str = "tuned") -> dict:
    """Train one SB3 baseline, testing it at the grid's checkpoints (attempts = episodes)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    family, formulation = method.split("_")
    variant, kwargs = sb3_kwargs(method, hyper)
    budget = cfg.get("budget_of", {}).get(method) or (cfg["budget"] if formulation == "goal" else cfg["budget_closed"])
    grid = checkpoints(budget, cfg["first_checkpoint"])
    env, test_env = make_env(task, formulation), make_env(task, formulation)
    sb3_seed = SeedTree(seed).child("rl_baselines").child(task).int_seed(method)
    Algo = {"sac": SAC, "ppo": PPO}[family]
    model = Algo("MlpPolicy", env, seed=sb3_seed, verbose=0, device="cpu", **kwargs)
    curve = _new_curve()
    n = len(placements)

    class Checkpoints(BaseCallback):
        def __init__(self):
            super().__init__()
            self.episodes, self.k, self.eval_s, self.t0 = 0, 0, 0.0, time.perf_counter()
            self.successes, self.first100 = 0, None   # training episodes that succeeded

        def _on_step(self) -> bool:
            dones = self.locals["dones"]
            self.episodes += int(np.sum(dones))
            self.successes += sum(bool(i.get("is_success")) for d, i in zip(dones, self.locals["infos"]) if d)
            if self.episodes == 100 and self.first100 is None:
                self.first100 = self.successes
            if self.episodes < grid[self.k]:
                return True
            t = time.perf_counter()
            train_wall = t - self.t0 - self.eval_s   # training only: earlier tests excluded
            s, _ = test_policy(self.model, test_env, placements)
            self.eval_s += time.perf_counter() - t
            _curve_point(curve, self.episodes, self.num_timesteps, s, n, train_wall)
            self.k += 1
            return not (s / n >= TARGET or self.k >= len(grid))

    cb = Checkpoints()
    model.learn(total_timesteps=budget * (1 if formulation == "goal" else 40) + 10, callback=cb)
    wall = curve["wall_s"][-1] if curve["wall_s"] else 0.0
    return {"curve": curve, "wall_s": wall, "eval_s": round(cb.eval_s, 2), "variant": variant, "sb3_kwargs": kwargs,
            "sb3_seed": int(sb3_seed), "training_episodes": cb.episodes, "training_successes": cb.successes,
            "training_successes_first_100": cb.first100,
            "physics_errors": int(env.get_wrapper_attr("physics_errors") + test_env.get_wrapper_attr("physics_errors"))}


def run(seed: int, quick: bool = False, tasks=TASKS, methods=METHODS, hyper: str = "tuned",
        budget: int | None = None, budget_closed: int | None = None, budget_of: dict | None = None,
        log=print) -> dict:
    """Every method on every task for one seed. Returns a JSON-able dict."""
    from neurocausal.training import sample_placements

    cfg = _config(quick, budget, budget_closed, budget_of)
    out = {"seed": seed, "tasks": {}}
    for task in tasks:
        placements = sample_placements(cfg["test_trials"], seed)
        res = {}
        for m in methods:
            t0 = time.perf_counter()
            res[m] = run_neurocausal(seed, task, cfg, placements) if m == "neurocausal" else \
                run_baseline(seed, task, m, cfg, placements, hyper)
            c = res[m]["curve"]
            log(f"  seed {seed} {task:5s} {m:11s}: {c['success_rate'][-1]:.0%} at {c['attempts'][-1]} attempts "
                f"({c['steps'][-1]} steps), train {res[m]['wall_s']:.0f} s, total {time.perf_counter() - t0:.0f} s",
                flush=True)
        out["tasks"][task] = {"placements": placements, "methods": res}
    return out


# ---------------------------------------------------------------------------- summary
def pooled_curve(curves: list) -> dict:
    """Pool per-seed curves over seeds at every attempt count any seed was tested at: each
    seed contributes its latest test at or before that count (a seed that stopped at the
    target stands at its last test afterwards). The pooled curve starts where every seed has
    a test and ends where a seed that did not reach the target ran out of budget. ``steps``
    is the mean of the environment steps the seeds had taken by their contributing tests."""
    out = _new_curve()
    out.pop("wall_s")
    for a in sorted({x for c in curves for x in c["attempts"]}):
        s = n = 0
        steps = []
        for c in curves:
            js = [j for j, x in enumerate(c["attempts"]) if x <= a]
            if not js:
                break                      # this seed has no test yet: not a pooled point
            j = js[-1]
            if a > c["attempts"][-1] and c["success_rate"][-1] < TARGET:
                return out                 # out of budget below the target: the curve ends
            s += c["successes"][j]
            n += c["trials"][j]
            steps.append(c["steps"][j])
        else:
            lo, hi = wilson_ci(s, n)
            out["attempts"].append(int(a))
            out["steps"].append(float(np.mean(steps)))
            out["successes"].append(s)
            out["trials"].append(n)
            out["success_rate"].append(s / n)
            out["wilson_low"].append(lo)
            out["wilson_high"].append(hi)
    return out


def final_pooled(curves: list) -> dict:
    """Each seed's last test (at its own budget, or where it reached the target), pooled."""
    s = sum(c["successes"][-1] for c in curves)
    n = sum(c["trials"][-1] for c in curves)
    lo, hi = wilson_ci(s, n)
    return {"success_rate": s / n, "successes": s, "trials": n, "wilson_low": lo, "wilson_high": hi,
            "attempts": [c["attempts"][-1] for c in curves], "steps": [c["steps"][-1] for c in curves]}


def summarise(per_seed: list, tasks, methods) -> dict:
    measured = {}
    for task in tasks:
        measured[task] = {}
        for m in methods:
            runs = [r["tasks"][task]["methods"][m] for r in per_seed]
            pc = pooled_curve([x["curve"] for x in runs])
            hit = [i for i, p in enumerate(pc["success_rate"]) if p >= TARGET]
            per95 = []
            for x in runs:
                c = x["curve"]
                k = next((i for i, p in enumerate(c["success_rate"]) if p >= TARGET), None)
                per95.append(None if k is None else c["attempts"][k])
            measured[task][m] = {
                "attempts": pc["attempts"], "success_rate": pc["success_rate"],
                "wilson_low": pc["wilson_low"], "wilson_high": pc["wilson_high"],
                "successes": pc["successes"], "trials": pc["trials"], "steps": pc["steps"],
                "attempts_to_95": pc["attempts"][hit[0]] if hit else None,
                "steps_to_95": pc["steps"][hit[0]] if hit else None,
                "attempts_to_95_per_seed": per95,
                "final_success_rate": pc["success_rate"][-1] if pc["success_rate"] else None,
                "final_attempts": pc["attempts"][-1] if pc["attempts"] else None,
                "final_per_seed": final_pooled([x["curve"] for x in runs]),
                "wall_s": float(np.mean([x["wall_s"] for x in runs])),
                "wall_s_per_seed": [x["wall_s"] for x in runs],
                **({"variant": runs[0]["variant"], "sb3_kwargs": runs[0]["sb3_kwargs"]} if m != "neurocausal" else {}),
            }
    return measured


COLORS = {"neurocausal": "k", "sac_goal": "tab:blue", "ppo_goal": "tab:orange", "sac_closed": "tab:green",
          "ppo_closed": "tab:red"}


def plot(result: dict, out_dir) -> list:
    """One figure per task: pooled held-out success vs attempts (log x), Wilson bands, the
    thesis's number and the 95 % target as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    paths = []
    n_seeds = len(result["seeds"])
    for task, by_method in result["measured"].items():
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for m, d in by_method.items():
            if not d["attempts"]:
                continue
            x = np.asarray(d["attempts"])
            ax.plot(x, 100 * np.asarray(d["success_rate"]), "-o", ms=3, color=COLORS.get(m), label=m)
            ax.fill_between(x, 100 * np.asarray(d["wilson_low"]), 100 * np.asarray(d["wilson_high"]),
                            color=COLORS.get(m), alpha=0.15, lw=0)
            f = d.get("final_per_seed")
            if f and (max(f["attempts"]) > x[-1] or abs(f["success_rate"] - d["success_rate"][-1]) > 1e-9):
                # each seed's last test at its own budget, pooled (the seeds' grids differ)
                xf = float(np.mean(f["attempts"]))
                ax.errorbar([xf], [100 * f["success_rate"]], yerr=[[100 * (f["success_rate"] - f["wilson_low"])],
                                                                   [100 * (f["wilson_high"] - f["success_rate"])]],
                            fmt="*", ms=10, color=COLORS.get(m), capsize=3,
                            label=f"{m}: each seed at its own budget (mean {xf:.0f})")
        ax.axhline(100 * THESIS[task]["success_rate"], color="0.4", ls="--", lw=1, label=THESIS[task]["label"])
        ax.axhline(100 * TARGET, color="0.6", ls=":", lw=1, label="95 % target")
        ax.set_xscale("log")
        ax.set_ylim(-2, 102)
        ax.set_xlabel("attempts (episodes)" + ("; neurocausal: stage 1 included" if task == "grasp" else ""))
        ax.set_ylabel("held-out success (%)")
        crit = "touch" if task == "touch" else "stable grasp"
        ax.set_title(f"{crit}: pooled over {n_seeds} seed(s), Wilson 95 % bands")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        paths.append(atomic_savefig(fig, pathlib.Path(out_dir) / f"rl_baselines_{task}.png", dpi=120))
        plt.close(fig)
    return paths


# ---------------------------------------------------------------------------- tuning pass
def tune(seeds, tasks, methods, cfg_args: dict, out_dir, log=print) -> dict:
    """The tuning pass: every variant of `VARIANTS` for each baseline, on development seeds
    only; the score is the mean held-out success at the last checkpoint (then its area)."""
    for s in seeds:
        if s not in DEV_SEEDS:
            raise ParameterError("--seed0/--seeds", list(seeds), "development seeds within 0-4 for --tune")
    cfg = _config(cfg_args["quick"], cfg_args["budget"], cfg_args["budget_closed"], cfg_args.get("budget_of"))
    res: dict = {}
    t_all = time.perf_counter()
    for task in tasks:
        res[task] = {}
        for m in [m for m in methods if m != "neurocausal"]:
            res[task][m] = {}
            for variant in VARIANTS[m.split("_")[0]]:
                runs = []
                for s in seeds:
                    from neurocausal.training import sample_placements

                    placements = sample_placements(cfg["test_trials"], s)
                    r = run_baseline(s, task, m, cfg, placements, variant)
                    runs.append(r)
                    c = r["curve"]
                    log(f"  tune {task} {m} {variant:14s} seed {s}: {c['success_rate'][-1]:.0%} at {c['attempts'][-1]} "
                        f"({r['wall_s']:.0f} s)", flush=True)
                res[task][m][variant] = {
                    "final_success_rate": float(np.mean([r["curve"]["success_rate"][-1] for r in runs])),
                    "mean_success_over_checkpoints": float(np.mean([np.mean(r["curve"]["success_rate"]) for r in runs])),
                    "curves": [r["curve"] for r in runs], "sb3_kwargs": runs[0]["sb3_kwargs"],
                    "wall_s": float(np.mean([r["wall_s"] for r in runs]))}
            best = max(res[task][m], key=lambda v: (res[task][m][v]["final_success_rate"],
                                                    res[task][m][v]["mean_success_over_checkpoints"]))
            res[task][m]["best"] = best
            log(f"  tune {task} {m}: best {best}", flush=True)
    _common.write_result(out_dir, NAME + "_tuning", thesis=THESIS, measured=res,
                         config={**cfg, "seeds": list(seeds), "variants": VARIANTS, "threads": 1},
                         seeds=list(seeds), per_seed=[], elapsed_s=time.perf_counter() - t_all)
    return res


def merge(paths, out_dir) -> dict:
    """One record from runs of the same configuration on other seeds (run one seed per
    process, pool them afterwards): per-seed records concatenated, the summary and figures
    recomputed, the elapsed times added."""
    import json

    recs = [json.loads(pathlib.Path(p).read_text()) for p in paths]
    keep = ("quick", "tasks", "methods", "hyper", "budget", "budget_closed", "budget_of", "test_trials")
    for r in recs[1:]:
        diff = [k for k in keep if r["config"].get(k) != recs[0]["config"].get(k)]
        if diff:
            raise ParameterError("--merge", paths, f"records with the same configuration (differ in {diff})")
    per_seed = [ps for r in recs for ps in r["per_seed"]]
    seeds = [ps["seed"] for ps in per_seed]
    if len(set(seeds)) != len(seeds):
        raise ParameterError("--merge", seeds, "records of distinct seeds")
    cfg = recs[0]["config"]
    measured = summarise(per_seed, cfg["tasks"], cfg["methods"])
    elapsed = sum(r["elapsed_s"] for r in recs)
    result = {"thesis": THESIS, "measured": measured, "config": cfg, "seeds": seeds, "per_seed": per_seed}
    _common.write_result(out_dir, NAME, thesis=THESIS, measured=measured, config=cfg, seeds=seeds,
                         per_seed=per_seed, elapsed_s=elapsed, extra={"merged_from": [str(p) for p in paths]})
    plot(result, out_dir)
    _print(measured, cfg["tasks"], cfg["methods"], seeds, elapsed, pathlib.Path(out_dir) / f"{NAME}.json")
    return result


def _print(measured, tasks, methods, seeds, elapsed, path) -> None:
    rows = []
    for task in tasks:
        for m in methods:
            d = measured[task][m]
            if not d["attempts"]:
                rows.append((f"{task} {m}", "", "no pooled checkpoint"))
                continue
            a95 = "not reached" if d["attempts_to_95"] is None else \
                f"{d['attempts_to_95']} attempts ({d['steps_to_95']:.0f} steps)"
            f = d["final_per_seed"]
            rows.append((f"{task} {m}", f"{100 * THESIS[task]['success_rate']:.0f}%",
                         f"{100 * f['success_rate']:.1f}% [{100 * f['wilson_low']:.1f}, {100 * f['wilson_high']:.1f}] "
                         f"({f['successes']}/{f['trials']}) at {'/'.join(map(str, f['attempts']))} attempts; "
                         f"to 95 %: {a95}; train {d['wall_s']:.0f} s/seed"))
    _common.print_table(rows, f"RL baselines ({len(seeds)} seeds {seeds}, {elapsed:.0f} s) -> {path}")


# ---------------------------------------------------------------------------- command line
def _parse_list(value: str, allowed, flag: str) -> tuple:
    items = tuple(v.strip() for v in value.split(",") if v.strip())
    bad = [v for v in items if v not in allowed]
    if bad or not items:
        raise ParameterError(flag, value, f"a comma-separated subset of {list(allowed)}")
    return items


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, default_seeds=5)
    ap.set_defaults(seed0=REPORT_SEED0, backend="rate", jobs=1)
    ap.add_argument("--budget", type=int, default=None,
                    help="baseline budget, attempts (episodes) per seed (default 50000; --quick 100)")
    ap.add_argument("--budget-closed", type=int, default=None,
                    help="closed-loop baselines' budget in episodes (default: --budget)")
    ap.add_argument("--budget-of", default="", metavar="METHOD=N,...",
                    help="per-baseline budgets overriding --budget/--budget-closed, e.g. sac_goal=2000,sac_closed=100")
    ap.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated subset of {list(TASKS)}")
    ap.add_argument("--methods", default=",".join(METHODS), help=f"comma-separated subset of {list(METHODS)}")
    ap.add_argument("--hyper", default="tuned",
                    help="baselines' hyper-parameters: 'tuned' (TUNED, default), 'defaults' (SB3's) or a variant name")
    ap.add_argument("--merge", nargs="+", default=None, metavar="JSON",
                    help="pool the per-seed records of earlier runs (rl_baselines.json files with the same "
                         "configuration but other seeds) into one record in --out, instead of running")
    ap.add_argument("--tune", action="store_true",
                    help="run the tuning pass (every variant) on development seeds 0-4 instead of the study")
    args = ap.parse_args(argv)
    _common.check_args(args)
    tasks = _parse_list(args.tasks, TASKS, "--tasks")
    methods = _parse_list(args.methods, METHODS, "--methods")
    budget_of = {}
    for item in (x.strip() for x in args.budget_of.split(",") if x.strip()):
        m, _, v = item.partition("=")
        if m not in BASELINES or not v.isdigit() or int(v) < 1:
            raise ParameterError("--budget-of", item, f"METHOD=N with METHOD in {list(BASELINES)} and N >= 1")
        budget_of[m] = int(v)
    for flag, v in (("--budget", args.budget), ("--budget-closed", args.budget_closed)):
        if v is not None and v < 1:
            raise ParameterError(flag, v, ">= 1")
    if args.quick and args.seeds == 5 and "--seeds" not in (argv if argv is not None else sys.argv[1:]):
        args.seeds = 1
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    if args.jobs != 1 or args.scheduler:
        print("note: this study runs in one process (--jobs and --scheduler are ignored)", file=sys.stderr)
    if args.backend != "rate":
        print("note: the neurocausal agent runs on the rate realisation in this study", file=sys.stderr)
    import torch

    torch.set_num_threads(1)
    pathlib.Path(args.out).mkdir(parents=True, exist_ok=True)
    if args.merge:
        return merge(args.merge, args.out)
    if args.tune:
        return tune(seeds, tasks, methods, {"quick": args.quick, "budget": args.budget,
                                            "budget_closed": args.budget_closed, "budget_of": budget_of}, args.out)
    if not args.quick and any(s in DEV_SEEDS for s in seeds):
        print(f"note: seeds {seeds} include development seeds 0-4 (the report seeds are 100-104)", file=sys.stderr)
    t0 = time.perf_counter()
    per_seed = [run(s, args.quick, tasks, methods, args.hyper, args.budget, args.budget_closed, budget_of)
                for s in seeds]
    measured = summarise(per_seed, tasks, methods)
    cfg = _config(args.quick, args.budget, args.budget_closed, budget_of)
    import stable_baselines3

    config = {"neurocausal_backend": "rate", "neurocausal_note": "rate realisation (numpy twin of the spiking "
              "circuits, same weights) for speed", "hyper": args.hyper, "tuned": TUNED if args.hyper == "tuned" else None,
              "quick": args.quick, "tasks": list(tasks), "methods": list(methods), "threads": 1, "processes": 1,
              "target": TARGET,
              "checkpoints": {m: checkpoints(cfg["budget_of"].get(m) or (cfg["budget"] if m.endswith("goal") else
                                                                        cfg["budget_closed"]), cfg["first_checkpoint"])
                              for m in methods if m != "neurocausal"},
              "variants": {m: dict(zip(("name", "sb3_kwargs"), sb3_kwargs(m, args.hyper))) for m in methods
                           if m != "neurocausal"},
              "closed_loop_env": {"control_steps": 5, "max_steps": 40}, "action_rescale": "[-1, 1]",
              "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__, **cfg}
    elapsed = time.perf_counter() - t0
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    path = _common.write_result(args.out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=elapsed)
    plot(result, args.out)
    _print(measured, tasks, methods, seeds, elapsed, path)
    return result


if __name__ == "__main__":
    _common.script(main)
