"""Stage 2: learning reach-to-grasp with F5 perturbations (thesis §4.3, table 4.2, figs 4.7-4.12).

A stage-1 agent (reach-to-touch, trained here with `reach_to_touch`'s agent and loop on the
*rate* realisation, 200 touch events, to save time) is given the F5 perturbation map. F5
perturbs the learned reach's goal; F1 removes the perturbation once the hand is within the
removal distance of the tube (§4.3.2); the reflex closes the fingers; the lift test grades the
grasp. Reproduced side by side with the thesis:

- table 4.2: stable-grasp success over 30 test trials after training on random placements
  (trial 1, thesis 25 %) and on a grid of placements with up to 30 attempts each (trial 2,
  thesis 50 %);
- fig 4.7 vs 4.8: the same training data read out by the averaging (parallel) network and by
  the serial population-code network, for the main agent and for fig 4.7's case (grid regime,
  reach refined to the executed goal, where the stable perturbations are multimodal); and the
  touch-only reach (no perturbation);
- fig 4.9: the population activity of a perturbation component and its readout;
- figs 4.10, 4.11: the perturbations of the training grasps as vectors over the workspace;
- fig 4.12: grasp success over a uniform grid spanning the workspace (grid-regime agent);
- the removal distance swept at test time (retinal units, the body schema's; the map trained at 0.043, about 2 cm);
- the *varied* table (issue 18, not in the thesis): both regimes trained and tested on tubes
  whose radius is drawn per placement (``--world``'s variation, default +-30 %), beside the
  same baselines, so that a constant perturbation has to fit every tube
  (``measured.varied``; the fixed-tube baselines are ``measured.baselines_fixed``);
- the constant-plan baselines: the mean of the learned map's proposals imposed on every test,
  and, because a map can learn two modes (one way below the shoulder, another above) whose
  mean works for neither, each mode too; ``constant_plan_best`` keeps the best per seed.

Training (stage 1 and stage 2) runs on ``--train-backend`` (default rate) by
``--learning-rule`` (default rate-outstar). With ``--train-backend spiking --learning-rule
r-stdp`` V1 -> F2/F4 and both F5 stages learn by reward-modulated STDP in their brian2 networks
during each attempt (issue 19); a spiking-trained run also trains the rate twin (the same rule
on the rate realisation: for r-stdp its mean field) on the same streams and tests it on the
same placements (``measured.agreement``). Fig 4.7's executed-goal regime, a readout comparison
on the rate twin, always trains on the rate realisation (by the same rule). The tests run on
``--backend`` (default spiking: V1 -> F2/F4 and both F5 stages as brian2 networks reading the
same weights).

    python studies/reach_to_grasp.py                       # 5 seeds, spiking tests
    python studies/reach_to_grasp.py --quick --backend rate --seeds 1 --out /tmp/q
    python studies/reach_to_grasp.py --train-backend spiking --learning-rule r-stdp   # learning in spikes
    python studies/reach_to_grasp.py --report --f5-frame hand   # F5 in the hand's axes
"""
from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import asdict, replace

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402
import reach_to_touch as rt  # noqa: E402

from neurocausal.grasp import GraspLearner, GraspParams, evaluate, share_spiking, train_grid, train_random  # noqa: E402
from neurocausal.circuits.premotor import PerturbationMapParams  # noqa: E402
from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import pooled_rate  # noqa: E402

NAME = "reach_to_grasp"
# F5 of this study, per perturbation frame (`--f5-frame`): a 16 cm range (PerturbationMapParams.
# scale in the body schema's retinal units; the package default 0.25 is about 12 cm; see
# docs/notes/2026-12-17-docstring-history.md). The default is the thesis's cartesian frame: in
# the hand frame one constant perturbation grasps nearly everywhere (the hand's axes carry the
# answer), so nothing learned would show. The cartesian map's learn_threshold 0.2 (the goal
# code within about 1.8 tuning widths) led on development seeds 0-4's fixed-tube tables, but
# over all four tables it is no better than 0.1 (docs/notes/2026-12-22-cartesian-f5.md).
F5_FRAMES = {"cartesian": PerturbationMapParams(frame="cartesian", scale=0.34, learn_threshold=0.2),
             "hand": PerturbationMapParams(frame="hand", scale=0.34)}
F5_FRAME = "cartesian"
F5_PARAMS = F5_FRAMES[F5_FRAME]
# Stage 2's learning in this study (the package's GraspParams defaults too, which keep F5's
# 12 cm range): exploration noise reflected at the code's edge, a dopamine dip for failures
# the critic expected to succeed (GraspParams.failure_dip), and a stable grasp teaching F2/F4
# the power-grasp posture: the object, as seen at the first touch, where the agent learned a
# held object sits in front of its palm (refine_target="palm", the learned grip). Chosen by
# measurement: see docs/notes/2026-12-17-docstring-history.md and -learned-not-given.md.
GRASP_PARAMS = GraspParams(component_bound="reflect", failure_dip=1.0, refine_target="palm")
# Fig 4.7's case: the same grid-regime learning with the reach refined to the executed goal
# of each stable grasp (the refinement before the palm one). Its goals lie 1-9 cm off the
# grasp posture, so the stable perturbations at one place spread into several modes, the
# data on which the thesis's averaging network failed. From the power-grasp posture they
# form one patch and the two readouts agree (see docs/notes/2026-12-17-docstring-history.md).
MULTIMODAL_PARAMS = GraspParams(component_bound="reflect", failure_dip=1.0, refine_target="goal")
THESIS = {
    "random_success_rate": 0.25,
    "grid_success_rate": 0.50,
    "test_trials": 30,
    "source": "thesis table 4.2, figs 4.7-4.12 (section 4.3)",
}


PLACEMENT_STREAMS = {"test": "SeedTree(seed).rng('test_placements')",
                     "train_random": "SeedTree(seed).child('train_random')",
                     "train_grid": "SeedTree(seed).child('train_grid') (order: .rng('grid_order'))",
                     "stage1": "SeedTree(seed).child('train_world')",
                     "fig412": "a fixed grid, world seeds 20000 + i",
                     "varied_test": "SeedTree(seed).rng('varied_test_placements'), world seeds 30000 + i",
                     "varied_train": "SeedTree(seed).child('varied_train_random' | 'varied_train_grid')"}


def _config(quick: bool) -> dict:
    if quick:
        return {"touch_events": 60, "random_attempts": 300, "grid_spacing_m": 0.08, "grid_max_attempts": 10,
                "grid_rounds": 2, "test_trials": 10, "fig412_spacing_m": 0.08, "removal_distances": [0.02, 0.043, 0.085],
                "object_removal_distances": [0.15]}
    # grid_rounds: passes over the grid (thesis: one, up to 30 attempts per place, until a
    # stable grasp). One pass is ~330 attempts, a fifth of the random regime's (passes
    # chosen by measurement: see docs/notes/2026-12-17-docstring-history.md).
    # test_trials: 60 per seed (the issue asks at least 30), 300 over 5 seeds.
    return {"touch_events": 200, "random_attempts": 1500, "grid_spacing_m": 0.04, "grid_max_attempts": 30,
            "grid_rounds": 6, "test_trials": 60, "fig412_spacing_m": 0.05,
            # removal distances in retinal units (the body schema's; 0.043 is about 2 cm); the
            # object rule measures palm to the object's centroid as seen (the tube's radius more)
            "removal_distances": [0.02, 0.043, 0.064, 0.106, 0.17], "object_removal_distances": [0.1, 0.15, 0.2]}


RATE_TRAINING = ("rate", "rate-outstar", "cython")   # (train backend, learning rule, codegen)


def train_stage1(world, seed: int, touches: int, train: tuple = RATE_TRAINING):
    """Stage 1 with reach_to_touch's agent and loop: on the rate realisation, or with
    ``train[0] == "spiking"`` by R-STDP in F2/F4's spiking network (``train``: see
    `RATE_TRAINING`). The agent is left on the rate realisation (`_clone` reads its weights)."""
    backend, rule, codegen = train
    agent = rt.make_agent(world, seed, backend, codegen, learning_rule=rule)
    seeds = SeedTree(seed)
    k = 0
    while agent.touch_events < touches and agent.attempts < 20 * touches:
        world.reset(seed=int(seeds.child("train_world").int_seed(str(k))))
        k += 1
        agent.attempt_touch(world, "tube")
    agent.brain.set_backend("rate")
    return agent


def _learner(world, stage1, seed: int, params, train: tuple = RATE_TRAINING) -> GraspLearner:
    """A stage-2 learner on a clone of ``stage1``, its F5 learning by ``train``'s rule; with a
    spiking ``train`` its maps run on private plastic networks (it learns in spikes)."""
    backend, rule, codegen = train
    L = GraspLearner(_clone(world, stage1, seed), params, f5_params=replace(F5_PARAMS, learning_rule=rule))
    if backend == "spiking":
        L.brain.set_backend("spiking", codegen)
    return L


def _clone(world, agent, seed):
    a = rt.make_agent(world, seed, "rate", "cython", learning_rule=agent.brain.f2f4.params.learning_rule)
    a.brain.f2f4.map.weights[...] = agent.brain.f2f4.weights
    a.brain.vta.v[...] = agent.brain.vta.v
    a.brain.body_schema.load_state(agent.brain.body_schema)
    a.touch_events = agent.touch_events
    return a


def _rate(tests) -> float:
    return float(np.mean([t["success"] for t in tests])) if tests else float("nan")


def _share(learners, backend: str, codegen: str) -> None:
    """Switch learners to ``backend``; spiking learners of this process share one compiled
    network per map structure (`neurocausal.grasp.share_spiking`)."""
    for L in learners:
        if backend == "spiking":
            share_spiking(L.brain, codegen)
        else:
            L.brain.set_backend(backend, codegen)


def warmup(backend: str, codegen: str) -> None:
    """Compile the shared spiking networks (F2/F4, F5.0, F5.1) once in this process, in the
    order a worker builds them, before the workers start."""
    if backend != "spiking":
        return
    world = rt.make_world()
    L = GraspLearner(rt.make_agent(world, 0, "rate", codegen), GRASP_PARAMS, f5_params=F5_PARAMS)
    share_spiking(L.brain, codegen)
    for m in L.brain.realisation.values():
        m.map.weights[...] = 0.01
        m.run(np.full(m.map.n_pre, 0.5))
        m.map.weights[...] = 0.0


def multimodality(log, f5, cell: float = 0.085, min_samples: int = 6, gap: float = 0.2) -> dict:
    """Are the successful perturbations at one place multimodal (thesis §4.3.3, fig 4.7)?

    The stable grasps of a training log are binned by the hand position of their goal
    (``cell`` m squares). In a bin with at least ``min_samples`` grasps, the averaging
    readout would return about their mean; the bin is *multimodal* when that mean lies
    farther than ``gap`` (component units) from every successful sample, i.e. in a hole
    between modes. Returns the number of bins, the multimodal ones and their fraction.
    """
    bins: dict = {}
    for e in log:
        if e["outcome"] != "STABLE_GRASP":
            continue
        h = f5.forward(np.asarray(e["goal"]))
        bins.setdefault((int(np.floor(h[0] / cell)), int(np.floor(h[1] / cell))), []).append(e["components"])
    n, multi, spread = 0, 0, []
    for comps in bins.values():
        if len(comps) < min_samples:
            continue
        c = np.asarray(comps, dtype=float)
        n += 1
        d = np.linalg.norm(c - c.mean(axis=0), axis=1)
        spread.append(float(np.median(d)))
        multi += bool(d.min() > gap)
    return {"bins": n, "multimodal_bins": multi, "fraction": multi / n if n else float("nan"),
            "median_spread": float(np.median(spread)) if spread else float("nan")}


def _world(d):
    """The study's tube world from a world-file dict (None: the default world)."""
    from neurocausal.worlds import World
    from neurocausal.worlds.worldfile import world_from_dict

    return World(objects=("tube",), config=world_from_dict(d or {}))


def run_varied(stage1, seed: int, cfg: dict, varied: dict, backend: str, codegen: str,
               train: tuple = RATE_TRAINING) -> dict:
    """The varied table: random and grid regimes trained on tubes drawn per placement, from
    the same stage-1 reach, tested on varied placements with the baselines (touch-only,
    untrained, random and constant perturbation), on ``backend``. Streams:
    ``SeedTree(seed).child('varied_train_random' | 'varied_train_grid')``,
    ``.rng('varied_test_placements')``."""
    world = _world(varied)
    rand, grid = _regimes(world, stage1, seed, cfg, train, "varied_")
    untrained = _learner(world, stage1, seed, GRASP_PARAMS, (RATE_TRAINING[0],) + train[1:])
    test_p = _test_placements(world, seed, cfg, "varied_")
    _share((rand, grid, untrained), backend, codegen)
    res = {"random": evaluate(rand, world, test_p, 30_000), "grid": evaluate(grid, world, test_p, 30_000),
           "touch_only": evaluate(rand, world, test_p, 30_000, perturb="none"),
           "untrained": evaluate(untrained, world, test_p, 30_000)}
    learned = [t["components"] for t in res["random"] if t["components"] is not None]
    mean = np.mean(learned, axis=0) if learned else np.zeros(2)
    res["constant_plan"] = evaluate(rand, world, test_p, 30_000, components=mean)
    res["random_plan"] = evaluate(rand, world, test_p, 30_000, perturb="random")
    res.update(mode_constant_tests(learned, rand, world, test_p, 30_000))
    radii = []
    for i, p in enumerate(test_p):   # the drawn radius of each test (records only)
        _, info = world.reset(seed=30_000 + i, options={"placements": {"tube": p}})
        radii.append(info["objects"]["tube"]["radius"])
    return {"tests": res, "trials": len(test_p), "radius_m": radii,
            **{k + "_successes": sum(t["success"] for t in v) for k, v in res.items()}}


def _regimes(world, stage1, seed: int, cfg: dict, train: tuple, prefix: str = "", params=None):
    """The random and grid regimes trained from ``stage1`` on streams
    ``SeedTree(seed).child(prefix + 'train_random' | prefix + 'train_grid')``; with ``params``
    (a `GraspParams`) the grid regime only, with those parameters (fig 4.7's case). Returns
    the learners; the random one carries ``training`` (its counters at the end of training:
    they go on counting the tests), the grid one ``grid_info``."""
    seeds = SeedTree(seed)
    if params is None:
        rand = _learner(world, stage1, seed, GRASP_PARAMS, train)
        train_random(rand, world, seeds.child(prefix + "train_random"), cfg["random_attempts"])
        rand.training = {"attempts": rand.attempts, "grasps": rand.grasps, "stable": rand.stable_grasps}
    gp = rt.grid_placements(world, cfg["grid_spacing_m"])
    grid = _learner(world, stage1, seed, params or GRASP_PARAMS, train)
    grid.grid_info = {**train_grid(grid, world, seeds.child(prefix + "train_grid"), gp,
                                   max_attempts=cfg["grid_max_attempts"], rounds=cfg["grid_rounds"]),
                      "placements": len(gp)}
    return grid if params is not None else (rand, grid)


def _test_placements(world, seed: int, cfg: dict, prefix: str = "") -> list:
    rng = SeedTree(seed).rng(prefix + "test_placements")
    return [world.sample_placement(rng, "full", "tube") for _ in range(cfg["test_trials"])]


def rate_twin(seed: int, cfg: dict, world, varied, rule: str, backend: str, codegen: str) -> dict:
    """The rate-trained twin of a spiking-trained run (issue 19, item 5): stages 1 and 2
    trained on the rate realisation by ``rule``'s mean field, on the same streams, both
    regimes tested on ``backend`` on the same placements and world seeds as the
    spiking-trained agents. Returns ``{"fixed.random": tests, ...}`` (also ``varied.*`` when
    ``varied`` is given)."""
    train = ("rate", rule, codegen)
    stage1 = train_stage1(world, seed, cfg["touch_events"], train)
    out = {}
    tables = [("fixed", world, "", 10_000)] + ([("varied", _world(varied), "varied_", 30_000)] if varied else [])
    for table, w, prefix, base in tables:
        rand, grid = _regimes(w, stage1, seed, cfg, train, prefix)
        test_p = _test_placements(w, seed, cfg, prefix)
        _share((rand, grid), backend, codegen)
        out[table + ".random"] = evaluate(rand, w, test_p, base)
        out[table + ".grid"] = evaluate(grid, w, test_p, base)
    return out


def use_frame(frame: str) -> None:
    """Set F5 for this process's learners to ``F5_FRAMES[frame]``: ``"cartesian"`` (the default,
    the thesis's §4.3.1: a shift of where the object is seen, so the perturbation that grasps
    differs from place to place) or ``"hand"`` (the hand's axes at the goal, so one displacement
    means one approach everywhere)."""
    global F5_PARAMS
    if frame not in F5_FRAMES:
        raise ParameterError("f5_frame", frame, f"one of {tuple(F5_FRAMES)}")
    F5_PARAMS = F5_FRAMES[frame]


def run(seed: int, quick: bool = False, backend: str = "spiking", codegen: str = "cython", progress: bool = True,
        world: dict | None = None, varied: dict | None = None, train_backend: str = "rate",
        learning_rule: str = "rate-outstar", f5_frame: str = F5_FRAME) -> dict:
    use_frame(f5_frame)   # each seed's worker process sets it (workers do not share globals)
    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    world = _world(world)
    train = (train_backend, learning_rule, codegen)
    stage1 = train_stage1(world, seed, cfg["touch_events"], train)
    t1 = time.perf_counter() - t0
    # trial 1: random placements; trial 2: the grid regime; untrained F5 for the baseline.
    # One stage-1 agent per seed, cloned for each regime.
    rand, grid = _regimes(world, stage1, seed, cfg, train)
    rand_training, ginfo = rand.training, grid.grid_info
    untrained = _learner(world, stage1, seed, GRASP_PARAMS, ("rate",) + train[1:])
    # fig 4.7's case: the same grid training draw; a readout comparison on the rate twin,
    # so it trains there (by the same rule) even in a spiking-trained run: a third of the
    # spiking training's attempts saved
    executed = _regimes(world, stage1, seed, cfg, (RATE_TRAINING[0],) + train[1:], params=MULTIMODAL_PARAMS)
    t_train = time.perf_counter() - t0
    test_p = _test_placements(world, seed, cfg)
    # fig 4.7 vs 4.8 on one realisation (the rate twin), same training data, same tests;
    # the removal sweep on the rate twin too; the rest on `backend`
    res = {
        "serial_rate": evaluate(rand, world, test_p, 10_000),
        "averaging": evaluate(rand, world, test_p, 10_000, readout="averaging"),
        "grid_serial_rate": evaluate(grid, world, test_p, 10_000),
        "grid_averaging": evaluate(grid, world, test_p, 10_000, readout="averaging"),
        "executed_serial_rate": evaluate(executed, world, test_p, 10_000),
        "executed_averaging": evaluate(executed, world, test_p, 10_000, readout="averaging"),
    }
    sweep = {}
    rule = rand.params.removal
    for d in cfg["removal_distances"]:
        rand.set_removal_distance(d, rule)
        sweep[str(d)] = _rate(evaluate(rand, world, test_p, 10_000))
    thesis_rule = {}
    for d in cfg["object_removal_distances"]:
        rand.set_removal_distance(d, "object")
        thesis_rule[str(d)] = _rate(evaluate(rand, world, test_p, 10_000))
    rand.set_removal_distance(rand.params.removal_distance, rule)
    t_rate = time.perf_counter() - t0
    _share((rand, grid, untrained), backend, codegen)
    res["random"] = evaluate(rand, world, test_p, 10_000)
    res["grid"] = evaluate(grid, world, test_p, 10_000)
    res["touch_only"] = evaluate(rand, world, test_p, 10_000, perturb="none")
    res["untrained"] = evaluate(untrained, world, test_p, 10_000)
    fig412 = evaluate(grid, world, rt.grid_placements(world, cfg["fig412_spacing_m"]), 20_000)
    # fig 4.9: one goal's component-0 activity and readout (the realisation's own activity)
    c = np.asarray(world.sample_placement(seeds.rng("fig49"), "full", "tube"))
    world.reset(seed=1, options={"placements": {"tube": tuple(c)}})
    _, v1, _ = rand.agent.perceive(world, "tube")
    goal = rand.agent.plan_reach(v1).goal
    fig49 = {}
    if np.all(np.isfinite(goal)):
        pr = rand.f5.propose(goal, rand.f5_realisations())
        code = rand.f5.component_code
        fig49 = {"activity": pr.activities[0].tolist(), "preferred": code.preferred.tolist(),
                 "wta_local": float(code.decode(pr.activities[0])) if pr.activities[0].sum() > 0 else None,
                 "mean": float(code.decode(pr.activities[0], method="mean")) if pr.activities[0].sum() > 0 else None,
                 "goal": goal.tolist()}
    _baselines(res, rand, world, test_p)
    out = {k + "_successes": sum(t["success"] for t in v) for k, v in res.items()}
    t_fixed = time.perf_counter() - t0
    varied_res = run_varied(stage1, seed, cfg, varied, backend, codegen, train) if varied is not None else None
    t_varied = time.perf_counter() - t0 - t_fixed
    twin = None
    if train_backend == "spiking":
        twin = {k: [t["success"] for t in v]
                for k, v in rate_twin(seed, cfg, world, varied, learning_rule, backend, codegen).items()}
    return {
        "seed": seed, "backend": backend, "realisation": rand.brain.info(),
        "tests": res, "trials": len(test_p), **out,
        "removal_sweep": sweep, "removal_rule": rule, "removal_sweep_object_rule": thesis_rule,
        "multimodality_random": multimodality(rand.log, rand.f5),
        "multimodality_grid": multimodality(grid.log, grid.f5),
        "multimodality_executed": multimodality(executed.log, executed.f5),
        "fig412": fig412, "fig412_successes": sum(t["success"] for t in fig412),
        "fig49": fig49,
        "train_log_random": rand.log, "train_log_grid": grid.log,
        "random_training": rand_training,
        "grid_training": ginfo,
        "physics_errors": rand.physics_errors + grid.physics_errors,
        "stage1_s": round(t1, 2), "train_s": round(t_train, 2), "rate_tests_s": round(t_rate - t_train, 2),
        "fixed_s": round(t_fixed, 2), "varied": varied_res, "varied_s": round(t_varied, 2),
        "train_backend": train_backend, "learning_rule": learning_rule, "rate_twin": twin,
        "elapsed_s": round(time.perf_counter() - t0, 2),
    }


def _baselines(res: dict, learner, world, test_p) -> None:
    """The baselines of the learned grasp (issue 17), on the learned reach, the same
    placements and world seeds, on the tests' realisation: a random perturbation per test
    (``random_plan``), and one constant perturbation for all, the mean of the learned map's
    own proposals on these placements (``constant_plan``). ``touch_only`` and ``untrained``
    are tested above. Run last: the random plan draws from the learner's generator."""
    learned = [t["components"] for t in res["random"] if t["components"] is not None]
    mean = np.mean(learned, axis=0) if learned else np.zeros(2)
    res["constant_plan"] = evaluate(learner, world, test_p, 10_000, components=mean)
    res["random_plan"] = evaluate(learner, world, test_p, 10_000, perturb="random")
    res.update(mode_constant_tests(learned, learner, world, test_p, 10_000))   # after: the random plan's draws as before


plan_modes = _common.plan_modes   # the two modes of the learned perturbations (2 x 2)


def mode_constant_tests(learned, learner, world, test_p, seed_base: int) -> dict:
    """Each mode of the learned perturbations (`plan_modes`) imposed as one constant plan on
    every test placement: ``constant_mode_0``, ``constant_mode_1``. The summary keeps the best
    of these and the mean per seed (``constant_plan_best``): a constant chosen on the tests,
    a bound the learned map has to beat rather than a fair draw."""
    modes = plan_modes(learned)
    return {f"constant_mode_{k}": evaluate(learner, world, test_p, seed_base, components=modes[k]) for k in (0, 1)}


def paired(per_seed: list, a: str, b: str) -> dict:
    """Tests that readout ``a`` grasped and ``b`` did not, and the reverse (same placements,
    same maps), with McNemar's exact two-sided p (a binomial test on the discordant pairs)."""
    from scipy.stats import binomtest

    only_a = sum(x["success"] and not y["success"] for r in per_seed for x, y in zip(r["tests"][a], r["tests"][b]))
    only_b = sum(y["success"] and not x["success"] for r in per_seed for x, y in zip(r["tests"][a], r["tests"][b]))
    p = binomtest(only_a, only_a + only_b, 0.5).pvalue if only_a + only_b else 1.0
    return {"only_" + a: int(only_a), "only_" + b: int(only_b), "mcnemar_p": float(p)}


def summarise(per_seed: list) -> dict:
    def pooled(key):
        return pooled_rate([r[key + "_successes"] for r in per_seed], [r["trials"] for r in per_seed])

    keys = ("random", "grid", "serial_rate", "averaging", "grid_serial_rate", "grid_averaging", "touch_only",
            "untrained", "executed_serial_rate", "executed_averaging", "random_plan", "constant_plan")
    m = {k: pooled(k) for k in keys}
    sweep = {d: float(np.mean([r["removal_sweep"][d] for r in per_seed])) for d in per_seed[0]["removal_sweep"]}
    obj = {d: float(np.mean([r["removal_sweep_object_rule"][d] for r in per_seed]))
           for d in per_seed[0]["removal_sweep_object_rule"]}
    best = max(sweep, key=sweep.get)
    f412 = pooled_rate([r["fig412_successes"] for r in per_seed], [len(r["fig412"]) for r in per_seed])

    def modal(key):
        bins = sum(r[key]["bins"] for r in per_seed)
        multi = sum(r[key]["multimodal_bins"] for r in per_seed)
        return {"bins": bins, "multimodal_bins": multi, "fraction": multi / bins if bins else float("nan"),
                "median_spread": float(np.nanmedian([r[key]["median_spread"] for r in per_seed]))}

    return {
        "random_success_rate": m["random"]["mean"],
        # the readouts are tested on the same placements: a paired (McNemar) comparison
        "readout_paired": {"random": paired(per_seed, "serial_rate", "averaging"),
                           "grid": paired(per_seed, "grid_serial_rate", "grid_averaging"),
                           "executed_goal": paired(per_seed, "executed_serial_rate", "executed_averaging")},
        "grid_success_rate": m["grid"]["mean"],
        # fig 4.7 vs 4.8: both readouts of the same trained maps, both on the rate twin
        "averaging_readout_success_rate": m["averaging"]["mean"],
        "population_readout_success_rate": m["serial_rate"]["mean"],
        "readout_gap": m["serial_rate"]["mean"] - m["averaging"]["mean"],
        "readout_gap_grid": m["grid_serial_rate"]["mean"] - m["grid_averaging"]["mean"],
        # fig 4.7's case: grid regime, reach refined to the executed goal (MULTIMODAL_PARAMS)
        "executed_goal_serial_success_rate": m["executed_serial_rate"]["mean"],
        "executed_goal_averaging_success_rate": m["executed_averaging"]["mean"],
        "readout_gap_executed_goal": m["executed_serial_rate"]["mean"] - m["executed_averaging"]["mean"],
        "population_readout_success_rate_spiking": m["random"]["mean"],
        "touch_only_success_rate": m["touch_only"]["mean"],
        "untrained_success_rate": m["untrained"]["mean"],
        "fig412_success_rate": f412["mean"],
        # the learned random-regime map's baselines, same placements and realisation (issue 17);
        # on the fixed tube here, on the varied tubes in "baselines" (issue 18)
        "baselines_fixed": {**{k: m[k] for k in ("random_plan", "constant_plan", "touch_only", "untrained")},
                            **_best_constant(per_seed)},
        **_varied_summary(per_seed),
        **_agreement(per_seed),
        "removal_rule": per_seed[0]["removal_rule"],
        "removal_sweep_rate_twin": sweep, "best_removal_distance": float(best),
        "removal_sensitivity": float(max(sweep.values()) - min(sweep.values())),
        "removal_sweep_object_rule_rate_twin": obj,
        "multimodality": {"random": modal("multimodality_random"), "grid": modal("multimodality_grid"),
                          "executed_goal": modal("multimodality_executed")},
        "detail": {**m, "fig412": f412},
    }


def _agreement(per_seed: list) -> dict:
    """``agreement`` (issue 19, item 5): per table, the spiking-trained agents' stable grasps
    beside their rate-trained twin's (`rate_twin`, the same placements), pooled with Wilson
    intervals, the difference and the fraction of placements with the same outcome; empty
    without a twin."""
    if not all(r.get("rate_twin") for r in per_seed):
        return {}
    out = {}
    for key in per_seed[0]["rate_twin"]:
        table, regime = key.split(".")
        spk = [[t["success"] for t in (r["tests"] if table == "fixed" else r["varied"]["tests"])[regime]]
               for r in per_seed]
        out[key] = _common.agreement(spk, [r["rate_twin"][key] for r in per_seed])
    return {"agreement": out}


VARIED_KEYS = ("random", "grid", "touch_only", "untrained", "constant_plan", "random_plan")


def _varied_summary(per_seed: list) -> dict:
    """``varied`` (both regimes on varied tubes, pooled with Wilson intervals) and
    ``baselines`` (measured on the varied tubes); empty when the varied table did not run."""
    runs = [r["varied"] for r in per_seed if r.get("varied")]
    if len(runs) != len(per_seed):
        return {}
    m = {k: pooled_rate([r[k + "_successes"] for r in runs], [r["trials"] for r in runs]) for k in VARIED_KEYS}
    return {"varied": {"random_success_rate": m["random"]["mean"], "grid_success_rate": m["grid"]["mean"],
                       "constant_gap": m["random"]["mean"] - m["constant_plan"]["mean"], "detail": m},
            "baselines": {**{k: m[k] for k in ("random_plan", "constant_plan", "touch_only", "untrained")},
                          **_best_constant(runs)}}


def _best_constant(runs: list) -> dict:
    """``constant_plan_best``: per seed the best of three constant plans, the mean of the
    learned proposals and its two modes (`mode_constant_tests`), pooled with a Wilson
    interval, over the seeds that measured the modes (seeds saved before they were are
    reused without them: ``seeds_measured`` says how many did); empty when none did."""
    runs = [r for r in runs if "constant_mode_0_successes" in r]
    if not runs:
        return {}
    best = [max(r[k + "_successes"] for k in CONSTANT_PLANS) for r in runs]
    return {"constant_plan_best": {**pooled_rate(best, [r["trials"] for r in runs]), "seeds_measured": len(runs)}}


CONSTANT_PLANS = ("constant_plan", "constant_mode_0", "constant_mode_1")   # `_best_constant` picks per seed


def _rolling(x, w: int) -> np.ndarray:
    x = np.asarray(x, float)
    w = max(1, min(w, len(x)))
    return np.convolve(x, np.ones(w) / w, mode="valid") if len(x) else np.zeros(0)


def _fig_success_vs_attempts(result: dict, out: pathlib.Path, plt, atomic_savefig):
    """The figure to look at first: stable-grasp success over training, every seed, both
    regimes, with the thesis's table 4.2 numbers as lines and each seed's test success.

    The training logs (``train_log_random``, ``train_log_grid``) hold the attempts that
    closed the hand on the tube (a grasp, stable or not), not the misses, so the x axis is
    the grasp count and the curve is the stable fraction of the last grasps; the fraction
    of *all* training attempts that ended stable (``random_training``) is marked apart.
    """
    per_seed = result["per_seed"]
    thesis = result.get("thesis", THESIS)
    fig, ax = plt.subplots(figsize=(8.4, 4.0))
    for regime, key, col, test_key, th in (("random", "train_log_random", "C0", "random", thesis["random_success_rate"]),
                                          ("grid", "train_log_grid", "C1", "grid", thesis["grid_success_rate"])):
        for k, r in enumerate(per_seed):
            ok = [e["outcome"] == "STABLE_GRASP" for e in r.get(key, [])]
            if not ok:
                continue
            w = max(5, len(ok) // 10)
            roll = _rolling(ok, w)
            ax.plot(np.arange(w, len(ok) + 1), roll, color=col, lw=1, alpha=0.75,
                    label=f"{regime} regime, training: stable / grasp (last {w} grasps)" if k == 0 else None)
            n = r.get("trials") or len(r["tests"].get(test_key, [])) or 1
            ax.plot([len(ok)], [r[test_key + "_successes"] / n], "D", color=col, mec="k", ms=6,
                    label=f"{regime} regime: test success per seed ({n} trials)" if k == 0 else None)
        ax.axhline(th, color=col, ls="--", lw=1, label=f"thesis, {regime}: {100 * th:.0f}% (table 4.2)")
    rt_ = [r["random_training"] for r in per_seed if r.get("random_training", {}).get("attempts")]
    if rt_:
        f = [t["stable"] / t["attempts"] for t in rt_]
        ax.plot([t["grasps"] for t in rt_], f, "o", mfc="none", color="C0", ms=6,
                label="random regime: stable / all training attempts")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(left=0)
    ax.set_xlabel("grasps during training (attempts that closed the hand)")
    ax.set_ylabel("stable-grasp success")
    ax.set_title(f"Reach-to-grasp: stable grasps in training and test\n({result['config']['backend']} tests, "
                 f"{len(per_seed)} seeds)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.text(0.01, 0.005, "misses (no grasp) are not in the training logs: the x axis counts grasps, "
             "not attempts", fontsize=6.5, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = atomic_savefig(fig, out / "success_vs_attempts.png", dpi=120)
    plt.close(fig)
    return path


def plot(result: dict, out_dir) -> list:
    """Figures 4.7-4.12, the removal sweep and the success overview (first); returns the
    paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig
    from neurocausal.worlds import World
    from neurocausal.worlds.kinematics import forward

    out = pathlib.Path(out_dir)
    per_seed = result["per_seed"]
    poly = World(objects=("tube",)).workspace("full")
    paths = [_fig_success_vs_attempts(result, out, plt, atomic_savefig)]
    r0 = per_seed[0]
    if r0["fig49"]:
        f = r0["fig49"]
        fig, ax = plt.subplots(figsize=(5.5, 3.2))
        ax.bar(f["preferred"], f["activity"], width=0.04, color="tab:blue")
        ax.axvline(f["wta_local"], color="k", label=f"WTA-local {f['wta_local']:.3f}")
        ax.axvline(f["mean"], color="tab:red", ls="--", label=f"mean {f['mean']:.3f}")
        ax.set_xlabel("component 0 (preferred value)")
        ax.set_ylabel("activity")
        ax.set_title(f"Fig 4.9: F5 component population ({result['config']['backend']})")
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(atomic_savefig(fig, out / "fig4_9_population.png", dpi=120))
        plt.close(fig)
    for key, name, title in (("train_log_random", "fig4_10_vectors_random.png", "Fig 4.10: training perturbations (random)"),
                             ("train_log_grid", "fig4_11_vectors_grid.png", "Fig 4.11: training perturbations (grid)")):
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.fill(poly[:, 0], poly[:, 1], color="0.92", zorder=0)
        log = [e for e in r0[key] if e["outcome"] == "STABLE_GRASP"]
        if log:
            h = np.array([forward(e["goal"]) for e in log])
            d = np.array([e["displacement"] for e in log])
            ax.quiver(h[:, 0], h[:, 1], d[:, 0], d[:, 1], angles="xy", scale_units="xy", scale=1, width=0.003)
        ax.set_aspect("equal")
        ax.set_title(f"{title}\nseed {r0['seed']}, {len(log)} stable grasps")
        fig.tight_layout()
        paths.append(atomic_savefig(fig, out / name, dpi=120))
        plt.close(fig)
    pts = np.array([[g["x"], g["y"]] for g in r0["fig412"]])
    frac = np.mean([[g["success"] for g in r["fig412"]] for r in per_seed], axis=0)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.fill(poly[:, 0], poly[:, 1], color="0.92", zorder=0)
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=frac, s=15 + 60 * frac, cmap="viridis", vmin=0, vmax=1, edgecolors="k",
                    linewidths=0.3)
    ax.set_aspect("equal")
    ax.set_title(f"Fig 4.12: stable grasps over a grid ({100 * result['measured']['fig412_success_rate']:.1f}%)")
    fig.colorbar(sc, ax=ax, shrink=0.7, label="fraction of seeds")
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig4_12_grid_success.png", dpi=120))
    plt.close(fig)
    sw = result["measured"]["removal_sweep_rate_twin"]
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    ax.plot([float(k) for k in sw], [100 * v for v in sw.values()], "o-",
            label=f"to the {result['measured']['removal_rule']} point (trained)")
    so = result["measured"]["removal_sweep_object_rule_rate_twin"]
    ax.plot([float(k) for k in so], [100 * v for v in so.values()], "s--", label="to the object (thesis)")
    ax.legend(fontsize=7)
    ax.set_xlabel("removal distance (retinal units; 0.043 is about 2 cm)")
    ax.set_ylabel("stable grasps (%)")
    ax.set_title("Removal distance sweep (§4.3.2, §7.3.1)")
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "removal_sweep.png", dpi=120))
    plt.close(fig)
    # fig 4.7 vs 4.8: both readouts of the same maps (rate twin), per seed; the main agent
    # (random regime) and fig 4.7's case (grid regime, reach refined to the executed goal)
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.2), sharey=True)
    x = np.arange(len(per_seed))
    for ax, (ks, kav, title) in zip(axes, (("serial_rate", "averaging", "random regime, palm refinement"),
                                           ("executed_serial_rate", "executed_averaging",
                                            "grid regime, executed-goal refinement"))):
        for j, (k, lab) in enumerate(((ks, "serial population (fig 4.8)"), (kav, "averaging (fig 4.7)"))):
            ax.bar(x + 0.38 * j, [100 * r[k + "_successes"] / r["trials"] for r in per_seed], width=0.38, label=lab)
        ax.set_xticks(x + 0.19, [str(r["seed"]) for r in per_seed])
        ax.set_xlabel("seed")
        ax.set_title(f"Readouts of the same F5: {title}", fontsize=8)
    axes[0].set_ylabel("stable grasps (%)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig4_7_vs_4_8_readouts.png", dpi=120))
    plt.close(fig)
    return paths


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, world=True, train=True)
    ap.add_argument("--f5-frame", choices=tuple(F5_FRAMES), default=F5_FRAME,
                    help=f"F5's perturbation frame (default {F5_FRAME}, the thesis's, where a constant "
                         "perturbation cannot fit every place; hand: the hand's axes at the goal)")
    args = ap.parse_args(argv)
    use_frame(args.f5_frame)
    _common.check_args(args)
    args.train_backend = args.train_backend or "rate"
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    fixed_world, varied_world = _common.study_worlds(args)
    t0 = time.perf_counter()
    per_seed = _common.run_seeds(run, seeds, args.jobs, warmup=lambda: warmup(args.backend, args.codegen),
                                 quick=args.quick, backend=args.backend, codegen=args.codegen,
                                 world=fixed_world, varied=varied_world, train_backend=args.train_backend,
                                 learning_rule=args.learning_rule, f5_frame=args.f5_frame)
    measured = summarise(per_seed)
    config = {"backend": args.backend, "codegen": args.codegen if "spiking" in (args.backend, args.train_backend) else None,
              "quick": args.quick, "jobs": args.jobs, "train_backend": args.train_backend,
              "learning_rule": args.learning_rule, "training_realisation": args.train_backend,
              "grasp": {k: v for k, v in GRASP_PARAMS.__dict__.items() if k != "move"},
              "grasp_fig4_7_case": {k: v for k, v in MULTIMODAL_PARAMS.__dict__.items() if k != "move"},
              "f5": asdict(replace(F5_PARAMS, learning_rule=args.learning_rule)), "world": fixed_world, "varied_world": varied_world,
              **_config(args.quick)}
    elapsed = time.perf_counter() - t0
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    path = _common.write_result(args.out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=elapsed, placement_streams=PLACEMENT_STREAMS)
    plot(result, args.out)
    d = measured["detail"]
    n = config["test_trials"]
    mm = measured["multimodality"]
    _common.print_table([
        (f"trial 1: random placements ({n} trials/seed)", "25%", _common.fmt_rate(d["random"])),
        (f"trial 2: grid training ({n} trials/seed)", "50%", _common.fmt_rate(d["grid"])),
        ("serial population readout (fig 4.8), rate twin", "better", _common.fmt_rate(d["serial_rate"])),
        ("averaging readout (fig 4.7), same maps, rate", "fails (no number)", _common.fmt_rate(d["averaging"])),
        ("  grid regime: serial / averaging (rate)", "-",
         f"{100 * d['grid_serial_rate']['mean']:.1f}% / {100 * d['grid_averaging']['mean']:.1f}%"),
        ("  executed-goal reach, grid: serial / averaging (rate)", "serial better",
         f"{100 * d['executed_serial_rate']['mean']:.1f}% / {100 * d['executed_averaging']['mean']:.1f}% "
         f"(gap {100 * measured['readout_gap_executed_goal']:+.1f}, McNemar p "
         f"{measured['readout_paired']['executed_goal']['mcnemar_p']:.2g})"),
        ("multimodal places (mean in a gap > 0.2)", "'very variable'",
         f"random {mm['random']['multimodal_bins']}/{mm['random']['bins']}, "
         f"grid {mm['grid']['multimodal_bins']}/{mm['grid']['bins']}, "
         f"executed-goal {mm['executed_goal']['multimodal_bins']}/{mm['executed_goal']['bins']} bins of 0.085 (about 4 cm)"),
        ("baseline: touch-only reach (no perturbation)", "-", _common.fmt_rate(d["touch_only"])),
        ("baseline: untrained F5", "-", _common.fmt_rate(d["untrained"])),
        ("baseline: random perturbation", "-", _common.fmt_rate(d["random_plan"])),
        ("baseline: constant perturbation (mean of the learned)", "-", _common.fmt_rate(d["constant_plan"])),
        *[("baseline: best constant (mean or a mode of the learned)", "-", _common.fmt_rate(v))
          for v in [measured["baselines_fixed"].get("constant_plan_best")] if v],
        ("fig 4.12 grid (grid-regime agent)", "right and middle", _common.fmt_rate(d["fig412"])),
        ("varied tubes: random / grid regime", "-",
         f"{_common.fmt_rate(measured['varied']['detail']['random'])} / "
         f"{_common.fmt_rate(measured['varied']['detail']['grid'])}"),
        ("  varied: constant / random perturbation, touch-only, untrained", "-",
         " / ".join(f"{100 * measured['baselines'][k]['mean']:.1f}%"
                    for k in ("constant_plan", "random_plan", "touch_only", "untrained"))),
        *[("  varied: best constant (mean or a mode of the learned)", "-", _common.fmt_rate(v))
          for v in [measured["baselines"].get("constant_plan_best")] if v],
        *[(f"agreement {k}: spiking-trained / rate-trained twin", "-",
           _common.fmt_agreement(v))
          for k, v in measured.get("agreement", {}).items()],
        (f"removal sweep (retinal units), {measured['removal_rule']} rule (rate)", "fixed, arbitrary",
         " ".join(f"{float(k):.3g}:{100 * v:.0f}%" for k, v in measured["removal_sweep_rate_twin"].items())),
        ("removal near the object (thesis rule, rate)", "-",
         " ".join(f"{float(k):.3g}:{100 * v:.0f}%"
                  for k, v in measured["removal_sweep_object_rule_rate_twin"].items())),
    ], f"Reach-to-grasp ({args.train_backend}-trained by {args.learning_rule}, {args.backend} tests, "
       f"{len(seeds)} seeds, {elapsed:.0f} s) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
