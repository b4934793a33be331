"""Stage 3: causative actions learned from their observed effects (thesis ch. 5, table 5.1,
§5.1.6-5.1.8, §7.3.2).

A stage-1 agent (reach-to-touch, 200 touches) and its stage-2 F5 perturbation map
(reach-to-grasp on the tube, with reach_to_grasp's settings: `STAGE2_PARAMS`) are given
the F5 causative map, the recognition pathway with its attention gate, AIP affordances and
dlPFC plan selection (`neurocausal.causative`).
Stage 3 presents a tube, a squashable or a lever at random; the agent chooses a plan from
the object's shape, tries it (random two-waypoint plans at first), and the recognised
effect on the attended object is the reward that labels and teaches the plan. Reproduced:

- table 5.1: 30 test trials on each object in the restricted area (about 20 % of the
  workspace; thesis grasp 86.7 %, squash 93.3 %, bend 73.3 %), the agent choosing the
  action itself; choice accuracy and execution success (success given the right choice)
  are reported apart;
- the same over the full workspace (the thesis only claimed that it generalises, §5.1.8);
- the attention ablation: a distractor object that the environment squashes or bends on
  its own (`World.poke`) during training, the gate on vs off; what the ungated agent
  wrongly learns (plans stored under effects on the distractor, the wrong affordances);
  and (issue 18) a distractor of the *same* kind beside the target, poked the same way,
  with the unattended gain of the spatial attention field swept over `GAIN_SWEEP`
  (``measured.attention.gain_sweep``): the gate is neural, so learning degrades as it opens;
- positive-only vs signed dopamine error: learning curves and final success;
- the posture stage (not in the thesis): the causative map without it, every plan on the
  reach goal's arm branch (the thesis's map), on the same stage-2 learner. This is also the
  ablation of F1's innate branch-change synergy (`neurocausal.circuits.motor.posture_route`,
  generic: made of the current and target postures and the joint limits only): without the
  posture stage no plan changes branch, so the synergy never runs (issue 17 item 4);
  ``measured.ablations.no_branch_change`` puts it beside the learned result;
- the *varied* table (issue 18, not in the thesis): stages 2 and 3 trained and tested on
  objects whose sizes and poses are drawn per placement (``--world``'s variation, default
  `neurocausal.worlds.objects.VARIED`: the squashable tilted and the lever turned up to
  +-40 deg), in both regions, beside the same forced-plan baselines (``measured.varied``;
  ``measured.baselines`` on the varied objects, ``measured.baselines_fixed`` on the fixed);
- the transition grasp -> causative (§7.3.2): grasp success on the tube over stage 2 and
  stage 3 training (what the agent did when it saw a tube, and a fixed forced-grasp test),
  with stage 2 consolidated (the main agent, `CausativeParams.learn_grasp` off) and with
  grasp learning going on through stage 3 (the same attempts).

The headline learners (stage 1, stage 2 in both regions and table 5.1's stage 3 in both
regions) train on ``--train-backend`` (default rate) by ``--learning-rule`` (default
rate-outstar). With ``--train-backend spiking`` F2/F4 and both F5 stages learn in their brian2
networks during each attempt (by R-STDP with ``--learning-rule r-stdp``), and in stage 3 the
causative map's stages do (the rest of the brain runs on the rate twin, as in
``recognition_delay``); a rate-trained twin of these learners (the same rule on the rate
realisation, the same streams) is then tested on the same placements
(``measured.agreement``, per table and action). The ablation and dopamine learners (grasp
learning going on, signed dopamine, no posture stage, the attention ablations) and the
varied table's stages 2 and 3 always train on the rate realisation, by the same rule (R-STDP:
its mean field). Table 5.1 in both regions is tested on ``--backend`` (default spiking:
V1 -> F2/F4, both F5 perturbation stages, the ten causative-map stages and the STS -> PF ->
F5m pathway as brian2 networks reading the same weights). The ablation and dopamine
comparisons are tested on the rate twin.

    python studies/causative_actions.py                       # 5 seeds, spiking tests
    python studies/causative_actions.py --quick --backend rate --seeds 1 --out /tmp/q
    python studies/causative_actions.py --train-backend spiking --learning-rule r-stdp   # learning in spikes
"""
from __future__ import annotations

import contextlib
import copy
import pathlib
import sys
import time
from dataclasses import asdict, replace

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402

from neurocausal.causative import (CausativeLearner, CausativeParams, _reset,  # noqa: E402
                                   evaluate_causative, train_causative)
from neurocausal.circuits.premotor import CausativeMapParams, PerturbationMapParams  # noqa: E402
from neurocausal.grasp import GraspLearner, GraspParams  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import pooled_rate  # noqa: E402
from neurocausal.training import make_touch_agent, train_touch  # noqa: E402

NAME = "causative_actions"
KINDS = ("tube", "squashable", "lever")
ACTION = {"tube": "grasp", "squashable": "squash", "lever": "bend"}
DISTRACTOR = {"tube": "squashable", "squashable": "lever", "lever": "squashable"}
# the attention sweep (issue 18): unattended gains of the STS -> PF spotlight, a same-kind
# distractor (named "<kind>_2" by the World) placed beside the target, at most BESIDE m away
GAIN_SWEEP = (0.0, 0.25, 0.5, 1.0)
BESIDE = 0.25
THESIS = {
    "restricted": {"grasp": 0.867, "squash": 0.933, "bend": 0.733},
    "test_trials": 30,
    "source": "thesis table 5.1 (section 5.1.7); full workspace and ablations: not measured in the thesis",
}


PLACEMENT_STREAMS = {"test": "SeedTree(seed).rng('test_placements'): per region, per kind, in KINDS order",
                     "varied_test": "SeedTree(seed).rng('varied_test_placements'), the same order; world seeds "
                                    "30000 + i (restricted), 40000 + i (full)",
                     "varied_training": "SeedTree(seed).child('varied_grasp_<region>' | 'varied_stage3_<region>')",
                     "stage2": "SeedTree(seed).child('grasp_<region>')",
                     "stage3": "SeedTree(seed).child('stage3_<condition>')",
                     "grasp_probe": "SeedTree(seed).rng('grasp_probe')"}


def _config(quick: bool) -> dict:
    if quick:
        return {"touch_events": 40, "grasp_attempts": 60, "full_grasp_attempts": 60, "causative_attempts": 90,
                "full_causative_attempts": 90,
                "ablation_attempts": 60,
                "test_trials": 3, "grasp_probe_every": 30, "grasp_probe_trials": 3, "p_poke": 0.5,
                "p_poke_same_kind": 1.0, "window": 30}
    # the full workspace is about 5 times the restricted area: stage 2 there as long as
    # reach_to_grasp's random regime. Stage-3 attempts where the tests stop improving
    # (chosen by measurement: see docs/notes/2026-12-17-docstring-history.md)
    return {"touch_events": 200, "grasp_attempts": 600, "full_grasp_attempts": 1500, "causative_attempts": 900,
            "full_causative_attempts": 1500,
            "ablation_attempts": 1000,
            "test_trials": 30, "grasp_probe_every": 150, "grasp_probe_trials": 10, "p_poke": 0.5,
            # the same-kind twin is poked on every attempt (at 0.5 the open gate cost 20 points,
            # not 30: docs/notes/2026-12-17-attention.md)
            "p_poke_same_kind": 1.0, "window": 150}


def _worlds(distractor: bool = False, same_kind: bool = False, config=None) -> dict:
    """One world per kind (with its distractor, or its same-kind twin); ``config`` a
    `WorldConfig` (default the default world)."""
    from neurocausal.worlds import World

    if same_kind:
        return {k: World(objects=(k, k), config=config) for k in KINDS}
    if distractor:
        return {k: World(objects=(k, DISTRACTOR[k]), config=config) for k in KINDS}
    return {k: World(objects=(k,), config=config) for k in KINDS}


def _beside(world, kind, seed, region):
    """The experimenter's scene for the same-kind ablation: the target ``kind`` in
    ``region``, its twin ``kind_2`` anywhere in the full workspace within `BESIDE` m of it
    (and apart from it by the world's separation)."""
    from neurocausal.worlds.objects import OBJECT_CLASSES

    rng = np.random.default_rng(seed)
    target = world.sample_placement(rng, region, kind)
    avoid = OBJECT_CLASSES[kind].key_points(world.config.object_config(kind), target)
    for _ in range(200):
        twin = world.sample_placement(rng, "full", kind, avoid=avoid)
        if np.hypot(twin[0] - target[0], twin[1] - target[1]) <= BESIDE:
            break
    world.reset(seed=seed, options={"placements": {kind: tuple(target), f"{kind}_2": tuple(twin)}})


# Stage 2 with reach_to_grasp's settings: a 16 cm F5 range, exploration noise reflected at
# the code's edge, a dopamine dip for expected failures, and a stable grasp teaching F2/F4
# the power-grasp posture (GraspParams.refine_target="palm"). Chosen by measurement:
# see docs/notes/2026-12-17-docstring-history.md.
STAGE2_PARAMS = GraspParams(component_bound="reflect", failure_dip=1.0, refine_target="palm")
STAGE2_F5_PARAMS = PerturbationMapParams(scale=0.34)   # retinal units, about 16 cm


RATE_TRAINING = ("rate", "rate-outstar", "cython")   # (train backend, learning rule, codegen)


def _stage1(seed: int, cfg: dict, world: dict | None, fixed, train: tuple = RATE_TRAINING):
    """Stage 1, the reach, in the fixed world ``fixed`` (``world``: its world-file dict, None
    for the default world), on ``train``'s realisation by its rule (see `RATE_TRAINING`).
    The agent is left on the rate realisation: the later stages copy it (`_stage2`)."""
    from neurocausal.training import touch_world

    backend, rule, codegen = train
    agent = make_touch_agent(seed, backend, codegen, world=fixed if world else None, learning_rule=rule)
    train_touch(agent, touch_events=cfg["touch_events"], world=touch_world("tube", fixed))
    if agent.brain.backend != "rate":
        agent.brain.set_backend("rate")
    return agent


def _stage2(stage1, seed: int, region: str, attempts: int, probe=None, config=None, stream: str = "grasp",
            train: tuple = RATE_TRAINING):
    """Stage 2 in ``region`` on a copy of the stage-1 agent; ``probe(learner, k)`` after each
    attempt; ``config`` the world (default the default one), ``stream`` names the seed stream;
    F5 learns by ``train``'s rule, with a spiking ``train`` in its brian2 networks (F2/F4's
    too: stage 2 teaches it the grasp posture). The learner is left on the rate realisation,
    its private plastic networks dropped (stage 3 runs its brain there, and copies it)."""
    from neurocausal.worlds import World

    backend, rule, codegen = train
    gl = GraspLearner(copy.deepcopy(stage1), STAGE2_PARAMS, f5_params=replace(STAGE2_F5_PARAMS, learning_rule=rule))
    if backend == "spiking":
        gl.brain.set_backend("spiking", codegen)
    world = World(objects=("tube",), config=config)
    seeds = SeedTree(seed).child(f"{stream}_{region}")
    for k in range(attempts):
        _reset(world, "tube", int(seeds.int_seed(str(k))), region)
        gl.attempt_grasp(world, "tube")
        if probe is not None:
            probe(gl, k)
    if gl.brain.backend != "rate":
        gl.brain.set_backend("rate")
    return gl


def _causative(grasp, train: tuple = RATE_TRAINING) -> CausativeLearner:
    """A headline stage-3 learner (thesis settings) on the stage-2 learner ``grasp``, its
    causative map learning by ``train``'s rule; with a spiking ``train`` the map's stages run
    on brian2 networks (plastic ones for r-stdp: learning in spikes) and the rest of the
    brain on the rate realisation, as in ``recognition_delay``."""
    backend, rule, codegen = train
    L = CausativeLearner(grasp, KINDS, CausativeParams(), map_params=CausativeMapParams(learning_rule=rule))
    if backend == "spiking":
        L.learn_in_spikes(codegen)
    return L


@contextlib.contextmanager
def _on_rate_twin(brain):
    """Run ``brain`` on its rate twin for a while, then give it back its realisation. Not
    `Brain.set_backend`: switching back would rebuild the plastic networks (a new compile,
    their traces lost). The probes use it so that they neither leave eligibility in the
    plastic networks of a learner training in spikes nor differ from its rate twin's."""
    if brain.backend == "rate":
        yield
        return
    saved = brain.backend, brain.realisation
    brain.backend, brain.realisation = "rate", {k: brain.rate_twin(k) for k in saved[1]}
    try:
        yield
    finally:
        brain.backend, brain.realisation = saved


def _grasp_probe(world, placements):
    """Forced grasps (no exploration, no learning) at fixed placements, rate twin."""
    def run(grasp_learner) -> float:
        ok = 0
        with _on_rate_twin(grasp_learner.brain):
            for i, pl in enumerate(placements):
                _reset(world, "tube", 50_000 + i, "full", placement=pl)
                ok += grasp_learner.attempt_grasp(world, "tube", learn=False, explore=False, stage="test").success
        return ok / len(placements)
    return run


def _probe_every(cfg: dict, probe, out: list):
    """Stage 2's hook (`_stage2`): the forced-grasp ``probe`` after every
    ``grasp_probe_every``-th attempt, ``[attempts, success]`` appended to ``out``."""
    def hook(gl, k):
        if (k + 1) % cfg["grasp_probe_every"] == 0:
            out.append([k + 1, probe(gl)])
    return hook


def _stage3_restricted(runs, worlds, seeds, cfg: dict, probe) -> None:
    """Stage 3 in the restricted area for each ``(learner, history, probes)`` of ``runs``, on
    the same streams, in chunks of ``grasp_probe_every`` attempts, the forced-grasp ``probe``
    after each chunk (the transition, §7.3.2; the probe draws from the grasp learner's
    generator, its rate realisation's noise, so a twin must be probed too). Histories and
    probes are extended in place."""
    n3, step = cfg["causative_attempts"], cfg["grasp_probe_every"]
    for k0 in range(0, n3, step):
        for L, hist, probes in runs:
            h = train_causative(L, worlds, seeds.child("stage3_restricted").child(str(k0)), min(step, n3 - k0),
                                "restricted")
            hist.extend(h)
            probes.append([cfg["grasp_attempts"] + k0 + len(h), probe(L.grasp)])


def _poker(p_poke: float, rng, same_kind: bool = False):
    """The environment's own cause: with probability ``p_poke`` per attempt, the distractor
    is poked at a random control step of the movement (squashed, or bent up or down); the
    same-kind twin ``kind_2`` with ``same_kind`` (a tube's twin cannot be poked: none)."""
    def external(kind):
        if rng.random() >= p_poke:
            return None
        step, direction = int(rng.integers(5, 100)), float(rng.choice([-1.0, 1.0]))
        name = f"{kind}_2" if same_kind else DISTRACTOR[kind]
        if same_kind and kind == "tube":
            return None

        def poke(world, k):
            if k == step:
                world.poke(name, direction=direction)
        return poke
    return external


def _summary(results: dict) -> dict:
    """{kind: rows} -> grasp/squash/bend success, choice accuracy, execution given the choice."""
    out, ok_choice, n = {}, 0, 0
    execution = {}
    for kind, rows in results.items():
        a = ACTION[kind]
        out[a] = float(np.mean([r["success"] for r in rows]))
        right = [r for r in rows if r["chosen_ok"]]
        execution[a] = float(np.mean([r["success"] for r in right])) if right else float("nan")
        ok_choice += len(right)
        n += len(rows)
    out["choice_accuracy"] = ok_choice / n if n else float("nan")
    out["execution"] = execution
    out["trials"] = {ACTION[k]: len(v) for k, v in results.items()}
    return out


def _baselines(learner, untrained, worlds, placements, seed_base: int) -> dict:
    """Table 5.1's baselines (issue 17), each object's afforded plan forced, on the same
    placements and world seeds, on the rate twin (the learned maps' weights): the learned
    plans themselves (``learned_forced``); one constant plan per action, the mean of the
    learned plans on these placements (``constant_plan``: F5's grasp components; the
    causative waypoints and posture); a random plan per test (``random_plan``); the reach
    alone (``touch_only``: no grasp perturbation, no waypoints); and maps that never learned
    (``untrained``: a fresh F5, causative map and AIP on the same stage-1 reach). Run after
    every other test: the random plan draws from the learner's generator."""
    learner.set_backend("rate")
    learned = evaluate_causative(learner, worlds, placements, seed_base, forced=True)
    const = {}
    for kind, rows in learned.items():
        if ACTION[kind] == "grasp":
            comps = [r["components"] for r in rows if r.get("components") is not None]
            const[kind] = {"components": np.mean(comps, axis=0) if comps else np.zeros(2)}
        else:
            ws = [r["waypoints"] for r in rows if r.get("waypoints") is not None]
            ps = [r["posture"] for r in rows if r.get("posture") is not None]
            const[kind] = {"waypoints": np.mean(ws, axis=0) if ws else np.zeros((2, 2)),
                           "posture": float(np.mean(ps)) if ps else None}
    zero = {k: ({"perturb": "none"} if ACTION[k] == "grasp" else {"waypoints": np.zeros((2, 2))}) for k in placements}
    rand = {k: ({"perturb": "random"} if ACTION[k] == "grasp" else {"waypoints": "random"}) for k in placements}
    out = {"learned_forced": learned,
           "constant_plan": evaluate_causative(learner, worlds, placements, seed_base, forced=True, per_kind=const),
           "touch_only": evaluate_causative(learner, worlds, placements, seed_base, forced=True, per_kind=zero),
           "random_plan": evaluate_causative(learner, worlds, placements, seed_base, forced=True, per_kind=rand),
           "untrained": evaluate_causative(untrained, worlds, placements, seed_base, forced=True)}
    # after the random plan (its draws as before): each mode of the learned plans as a constant
    for m, plans in enumerate(_mode_plans(learned)):
        out[f"constant_mode_{m}"] = evaluate_causative(learner, worlds, placements, seed_base, forced=True, per_kind=plans)
    return out


def _mode_plans(learned: dict) -> tuple:
    """The two modes of each kind's learned plans (`_common.plan_modes` on the grasp
    components, or on the waypoints and posture flattened), as two forced-plan dicts: a map
    that bends a lever up in one pose and down in another has two modes, and their mean (the
    ``constant_plan``) lies between them. The best of mean and modes is a constant chosen on
    the tests: a bound the learned map has to beat."""
    plans = ({}, {})
    for kind, rows in learned.items():
        if ACTION[kind] == "grasp":
            comps = [r["components"] for r in rows if r.get("components") is not None]
            modes = _common.plan_modes(comps) if comps else np.zeros((2, 2))
            for m in (0, 1):
                plans[m][kind] = {"components": modes[m]}
            continue
        ok = [r for r in rows if r.get("waypoints") is not None]
        has_posture = bool(ok) and all(r.get("posture") is not None for r in ok)
        x = [np.append(np.ravel(r["waypoints"]), r["posture"] if has_posture else []) for r in ok]
        modes = _common.plan_modes(x) if x else np.zeros((2, 4))
        for m in (0, 1):
            plans[m][kind] = {"waypoints": np.reshape(modes[m][:4], (2, 2)),
                              "posture": float(modes[m][4]) if has_posture else None}
    return plans


def _curve(hist, window: int) -> dict:
    """Rolling success of the afforded action per kind over stage-3 attempts."""
    out = {}
    for kind in KINDS:
        idx = [i for i, h in enumerate(hist) if h["kind"] == kind]
        s = np.array([hist[i]["afforded"] for i in idx], dtype=float)
        w = max(1, min(window // 3, len(s)))
        roll = np.convolve(s, np.ones(w) / w, mode="valid") if len(s) else np.zeros(0)
        out[kind] = {"attempt": [int(idx[i + w - 1]) for i in range(len(roll))], "success": roll.round(4).tolist()}
    return out


def _final(hist, window: int) -> float:
    tail = hist[-window:]
    return float(np.mean([h["afforded"] for h in tail])) if tail else float("nan")


def _elbow_up(learner, effect: str) -> float:
    """Fraction of the plans stored under ``effect`` that ran with the elbow up."""
    ps = [e["posture"] for e in learner.log if e["effect"] == effect and e.get("posture") is not None]
    return float(np.mean(np.asarray(ps) < 0)) if ps else float("nan")


def _wrong(learner) -> dict:
    """What a learner stored under effects on objects it was not attending to."""
    log = learner.log
    n = len(log)
    unatt = [e for e in log if not e["attended"]]
    pairs = {}
    for e in unatt:
        k = f"{e['target_kind']}->{e['effect']}"
        pairs[k] = pairs.get(k, 0) + 1
    return {"learned_plans": n, "from_unattended": len(unatt), "fraction_unattended": len(unatt) / n if n else 0.0,
            "by_target_and_effect": pairs}


def _aip_wrong(learner, worlds, placements) -> dict:
    """AIP's mean value of each plan on each object's shapes (the affordances it learned)."""
    out = {}
    for kind in KINDS:
        vals = []
        for i, pl in enumerate(placements[kind]):
            w = worlds[kind]
            _reset(w, kind, 60_000 + i, "full", placement=pl)
            _, _, feats = learner.agent.perceive(w, kind)
            vals.append(learner.aip.bias(feats))
        out[kind] = dict(zip(learner.aip.plans, np.mean(vals, axis=0).round(3).tolist()))
    return out


def run_varied(stage1, seed: int, cfg: dict, varied: dict, backend: str, codegen: str,
               learning_rule: str = "rate-outstar") -> dict:
    """The varied table: stages 2 and 3 (the main agent's settings) trained in both regions
    on objects drawn per placement (``varied``, a world-file dict), from the same stage-1
    reach, on the rate realisation by ``learning_rule``; table 5.1 tested on ``backend``, the
    forced-plan baselines on the rate twin, all on varied test placements."""
    from neurocausal.worlds.worldfile import world_from_dict

    wcfg = world_from_dict(varied)
    seeds = SeedTree(seed)
    worlds = _worlds(config=wcfg)
    rng = seeds.rng("varied_test_placements")
    tests = {r: {k: [worlds[k].sample_placement(rng, r, k) for _ in range(cfg["test_trials"])] for k in KINDS}
             for r in ("restricted", "full")}
    base = {"restricted": 30_000, "full": 40_000}
    learners = {}
    for reg, n2, n3 in (("restricted", cfg["grasp_attempts"], cfg["causative_attempts"]),
                        ("full", cfg["full_grasp_attempts"], cfg["full_causative_attempts"])):
        train = ("rate", learning_rule, codegen)
        gl = _stage2(stage1, seed, reg, n2, config=wcfg, stream="varied_grasp", train=train)
        L = _causative(gl, train)
        train_causative(L, worlds, seeds.child(f"varied_stage3_{reg}"), n3, reg)
        learners[reg] = L
    untrained = CausativeLearner(GraspLearner(copy.deepcopy(stage1), STAGE2_PARAMS, f5_params=STAGE2_F5_PARAMS), KINDS,
                                 CausativeParams())
    table = {}
    for reg, L in learners.items():
        L.set_backend(backend, codegen)
        table[reg] = _summary(evaluate_causative(L, worlds, tests[reg], base[reg]))
    baselines = {reg: {k: _summary(v) for k, v in _baselines(L, untrained, worlds, tests[reg], base[reg]).items()}
                 for reg, L in learners.items()}
    dims = {}
    for reg in ("restricted", "full"):   # what each test drew (records only)
        dims[reg] = {}
        for k in KINDS:
            dims[reg][k] = []
            for i, pl in enumerate(tests[reg][k]):
                _, info = worlds[k].reset(seed=base[reg] + i, options={"placements": {k: tuple(pl)}})
                dims[reg][k].append(info["objects"][k])
    return {"table": table, "baselines": baselines, "objects": dims}


def _attention_training(base, seeds, cfg, config=None, map_params=None) -> dict:
    """The attention ablations' stage 3 from the stage-2 learner ``base``, rate twin: a
    distractor of another kind, gate on (True) vs off (False); and a same-kind twin beside
    the target at each unattended gain of `GAIN_SWEEP` ("sweep": {gain: (learner, history)}).
    Gain 1 is the open gate: ``CausativeParams(gate=False)`` gives every site that gain.
    ``map_params``: the causative map's (default `CausativeMapParams()`)."""
    dworlds = _worlds(distractor=True, config=config)
    abl = {}
    for gate in (True, False):
        L = CausativeLearner(copy.deepcopy(base), KINDS, CausativeParams(gate=gate), map_params=map_params)
        h = train_causative(L, dworlds, seeds.child("stage3_distractor"), cfg["ablation_attempts"], "restricted",
                            external=_poker(cfg["p_poke"], seeds.rng(f"poke_{gate}")))
        abl[gate] = (L, h)
    abl["sweep"] = _same_kind_sweep(base, seeds, cfg, config, map_params)
    return abl


def _same_kind_sweep(base, seeds, cfg, config=None, map_params=None) -> dict:
    """Stage 3 from ``base`` with a same-kind twin beside the target, poked, at each
    unattended gain of `GAIN_SWEEP`: {gain: (learner, history)} (rate twin)."""
    from neurocausal.circuits.recognition import RecognitionParams

    tworlds = _worlds(same_kind=True, config=config)
    names = tuple(n for k in KINDS for n in (k, f"{k}_2"))
    sweep = {}
    for gu in GAIN_SWEEP:
        L = CausativeLearner(copy.deepcopy(base), names, CausativeParams(), map_params=map_params,
                             recognition_params=RecognitionParams(unattended_gain=gu))
        h = train_causative(L, tworlds, seeds.child("stage3_same_kind"), cfg["ablation_attempts"], "restricted",
                            external=_poker(cfg["p_poke_same_kind"], seeds.rng("poke_same_kind"), same_kind=True),
                            reset=_beside)
        sweep[gu] = (L, h)
    return sweep


def _attention_tests(sweep: dict, worlds, placements) -> dict:
    """Each swept learner's table-5.1 test (rate twin, no distractor, restricted placements)
    and what it stored from effects outside its spotlight."""
    rows = []
    for gu, (L, _) in sweep.items():
        t = _summary(evaluate_causative(L, worlds, placements, 10_000))
        rows.append({"unattended_gain": gu, "test": t, "learned": _wrong(L)})
    return {"gain_sweep": rows}


def run_attention(seed: int, quick: bool = False) -> dict:
    """Only the same-kind attention sweep (stages 1-2 as `run`, then `_attention_training`'s
    sweep and its tests): what `measured.attention` is made of, on its own."""
    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    stage1 = make_touch_agent(seed, "rate", "cython")
    train_touch(stage1, touch_events=cfg["touch_events"])
    worlds = _worlds()
    rng = seeds.rng("test_placements")
    tests = {r: {k: [worlds[k].sample_placement(rng, r, k) for _ in range(cfg["test_trials"])] for k in KINDS}
             for r in ("restricted", "full")}
    base = _stage2(stage1, seed, "restricted", cfg["grasp_attempts"])
    sweep = _same_kind_sweep(base, seeds, cfg)
    return {"seed": seed, "attention": _attention_tests(sweep, worlds, tests["restricted"]),
            "elapsed_s": round(time.perf_counter() - t0, 1)}


def _gain_sweep(per_seed) -> list:
    """Pooled over seeds, per unattended gain: success per action (Wilson intervals),
    the mean of squash and bend, choice accuracy, and the plans learned from effects
    outside the spotlight."""
    out = []
    for i, gu in enumerate(GAIN_SWEEP):
        rows = [r["attention"]["gain_sweep"][i] for r in per_seed]
        d = {"unattended_gain": gu}
        for a in ("grasp", "squash", "bend"):
            d[a] = float(np.mean([r["test"][a] for r in rows]))
        d["effects"] = 0.5 * (d["squash"] + d["bend"])
        d["choice_accuracy"] = float(np.mean([r["test"]["choice_accuracy"] for r in rows]))
        d["stats"] = {a: pooled_rate([int(round(r["test"][a] * r["test"]["trials"][a])) for r in rows],
                                     [r["test"]["trials"][a] for r in rows]) for a in ("grasp", "squash", "bend")}
        d["stats"]["effects"] = pooled_rate(
            [sum(int(round(r["test"][a] * r["test"]["trials"][a])) for a in ("squash", "bend")) for r in rows],
            [r["test"]["trials"]["squash"] + r["test"]["trials"]["bend"] for r in rows])
        d["fraction_learned_from_unattended"] = float(np.mean([r["learned"]["fraction_unattended"] for r in rows]))
        out.append(d)
    return out


def run(seed: int, quick: bool = False, backend: str = "spiking", codegen: str = "cython", progress: bool = True,
        world: dict | None = None, varied: dict | None = None, train_backend: str = "rate",
        learning_rule: str = "rate-outstar") -> dict:
    """One seed: every table, ablation and test (see the module docstring). The headline
    learners train on ``train_backend`` by ``learning_rule``; the ablation learners on the rate
    realisation by the same rule. A spiking-trained seed also trains and tests the rate twin
    (``rate_trained_twin``, beside the table's own outcomes ``table_outcomes``)."""
    from neurocausal.worlds.worldfile import world_from_dict

    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    timing = {}
    train = (train_backend, learning_rule, codegen)
    ablation_map = CausativeMapParams(learning_rule=learning_rule)   # the ablations: the rule on the rate realisation
    fixed = world_from_dict(world or {})   # the fixed table's world (--world's, objects that never vary)
    # stage 1: the reach, in that world
    stage1 = _stage1(seed, cfg, world, fixed, train)
    timing["stage1_s"] = round(time.perf_counter() - t0, 1)
    worlds = _worlds(config=fixed)
    rng = seeds.rng("test_placements")
    tests = {r: {k: [worlds[k].sample_placement(rng, r, k) for _ in range(cfg["test_trials"])] for k in KINDS}
             for r in ("restricted", "full")}
    from neurocausal.worlds import World

    probe_world = World(objects=("tube",), config=fixed)
    probe_rng = seeds.rng("grasp_probe")
    probe_pl = [probe_world.sample_placement(probe_rng, "restricted", "tube") for _ in range(cfg["grasp_probe_trials"])]
    probe = _grasp_probe(probe_world, probe_pl)
    # stage 2 in each region; the restricted one records the transition curve
    transition = {"stage2_probe": [], "stage3_probe": [], "stage3_probe_grasp_learning": []}
    gl_r = _stage2(stage1, seed, "restricted", cfg["grasp_attempts"],
                   _probe_every(cfg, probe, transition["stage2_probe"]), config=fixed, train=train)
    gl_f = _stage2(stage1, seed, "full", cfg["full_grasp_attempts"], config=fixed, train=train)
    timing["stage2_s"] = round(time.perf_counter() - t0 - timing["stage1_s"], 1)
    # the stage-2 learner every restricted condition starts from (on the rate realisation,
    # no plastic networks in the copies: `_stage2` left it there)
    base_r = copy.deepcopy(gl_r)
    n3 = cfg["causative_attempts"]
    # stage 3, restricted, thesis settings (positive-only dopamine, gate on; stage 2
    # consolidated); and the same attempts with grasp learning going on (§7.3.2)
    main = _causative(gl_r, train)
    going_on = CausativeLearner(copy.deepcopy(base_r), KINDS, CausativeParams(learn_grasp=True),
                                map_params=ablation_map)
    hist_main, hist_going = [], []
    _stage3_restricted(((main, hist_main, transition["stage3_probe"]),
                        (going_on, hist_going, transition["stage3_probe_grasp_learning"])), worlds, seeds, cfg, probe)
    # stage 3, full workspace
    full = _causative(gl_f, train)
    hist_full = train_causative(full, worlds, seeds.child("stage3_full"), cfg["full_causative_attempts"], "full")
    # signed dopamine
    signed = CausativeLearner(copy.deepcopy(base_r), KINDS, CausativeParams(rpe="signed"), map_params=ablation_map)
    hist_signed = train_causative(signed, worlds, seeds.child("stage3_restricted_signed"), n3, "restricted")
    # the thesis's map: no posture stage, every plan on the reach goal's arm branch; the
    # ablation of F1's branch-change synergy (measured.ablations.no_branch_change)
    flat = CausativeLearner(copy.deepcopy(base_r), KINDS, CausativeParams(),
                            map_params=replace(ablation_map, posture=False))
    hist_flat = train_causative(flat, worlds, seeds.child("stage3_restricted_no_posture"), n3, "restricted")
    # attention ablation: a distractor the environment pokes, gate on vs off; and the
    # same-kind distractor beside the target, the unattended gain swept (issue 18)
    abl = _attention_training(base_r, seeds, cfg, config=fixed, map_params=ablation_map)
    sweep = abl.pop("sweep")
    timing["stage3_s"] = round(time.perf_counter() - t0 - timing["stage1_s"] - timing["stage2_s"], 1)
    # tests: the ablations and dopamine comparison on the rate twin (a map that learned in
    # spikes is moved there first)
    if main.cmap.backend != "rate":
        main.set_backend("rate")
    rate_tests = {
        "positive": evaluate_causative(main, worlds, tests["restricted"], 10_000),
        "signed": evaluate_causative(signed, worlds, tests["restricted"], 10_000),
        "no_posture": evaluate_causative(flat, worlds, tests["restricted"], 10_000),
        "grasp_learning": evaluate_causative(going_on, worlds, tests["restricted"], 10_000),
        "gate_on": evaluate_causative(abl[True][0], worlds, tests["restricted"], 10_000),
        "gate_off": evaluate_causative(abl[False][0], worlds, tests["restricted"], 10_000),
    }
    attention = _attention_tests(sweep, worlds, tests["restricted"])
    t_rate = time.perf_counter()
    # table 5.1 on the test backend
    for L in (main, full):
        L.set_backend(backend, codegen)
    res = {"restricted": evaluate_causative(main, worlds, tests["restricted"], 10_000),
           "full": evaluate_causative(full, worlds, tests["full"], 20_000)}
    timing["tests_s"] = round(time.perf_counter() - t_rate, 1)
    t_base = time.perf_counter()
    untrained = CausativeLearner(GraspLearner(copy.deepcopy(stage1), STAGE2_PARAMS, f5_params=STAGE2_F5_PARAMS), KINDS,
                                 CausativeParams())
    baselines = {r: _baselines(L, untrained, worlds, tests[r], 10_000 if r == "restricted" else 20_000)
                 for r, L in (("restricted", main), ("full", full))}
    timing["baselines_s"] = round(time.perf_counter() - t_base, 1)
    t_var = time.perf_counter()
    varied_res = run_varied(stage1, seed, cfg, varied, backend, codegen, learning_rule) if varied is not None else None
    timing["varied_s"] = round(time.perf_counter() - t_var, 1)
    twin = None
    if train_backend == "spiking":   # issue 19 item 5: the rate-trained twin, the same tests
        t_twin = time.perf_counter()
        twin = rate_twin(seed, cfg, world, fixed, worlds, tests, probe, learning_rule, backend, codegen)
        timing["rate_trained_twin_s"] = round(time.perf_counter() - t_twin, 1)
    # transition: what the agent got on tube presentations, stage 2 then stage 3
    tube3 = [h["afforded"] for h in hist_main if h["kind"] == "tube"]
    tube3g = [h["afforded"] for h in hist_going if h["kind"] == "tube"]

    def fifth(v, last):
        if not v:
            return None
        n = max(1, len(v) // 5)
        return float(np.mean(v[-n:] if last else v[:n]))
    win = cfg["window"]
    return {
        "seed": seed,
        "table": {r: _summary(v) for r, v in res.items()},
        "table_outcomes": {k: v for r, rows in res.items() for k, v in _outcomes(r, rows).items()},
        "train_backend": train_backend, "learning_rule": learning_rule, "rate_trained_twin": twin,
        "baselines": {r: {k: _summary(v) for k, v in b.items()} for r, b in baselines.items()},
        "rate_twin": {k: _summary(v) for k, v in rate_tests.items()},
        "curves": {"positive": _curve(hist_main, win), "signed": _curve(hist_signed, win),
                   "full": _curve(hist_full, win), "no_posture": _curve(hist_flat, win)},
        "final_training_success": {"positive": _final(hist_main, win), "signed": _final(hist_signed, win),
                                   "no_posture": _final(hist_flat, win)},
        "posture": {"squash_plans_elbow_up": _elbow_up(main, "squash"), "bend_plans_elbow_up": _elbow_up(main, "bend")},
        "ablation": {
            "gate_on": {"test": _summary(rate_tests["gate_on"]), "learned": _wrong(abl[True][0]),
                        "aip": _aip_wrong(abl[True][0], worlds, tests["restricted"])},
            "gate_off": {"test": _summary(rate_tests["gate_off"]), "learned": _wrong(abl[False][0]),
                         "aip": _aip_wrong(abl[False][0], worlds, tests["restricted"])},
            "pokes_per_attempt": cfg["p_poke"],
        },
        "attention": attention,
        "transition": {**transition, "tube_trials_stage3_first": fifth(tube3, False),
                       "tube_trials_stage3_last": fifth(tube3, True),
                       "tube_trials_stage3_first_grasp_learning": fifth(tube3g, False),
                       "tube_trials_stage3_last_grasp_learning": fifth(tube3g, True),
                       "stage2_attempts": cfg["grasp_attempts"]},
        "plans_tried": {p: sum(h["plan"] == p for h in hist_main) for p in ("touch", "grasp", "squash", "bend")},
        "physics_errors": main.physics_errors + full.physics_errors,
        "varied": varied_res,
        "timing": timing,
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }


def rate_twin(seed: int, cfg: dict, world: dict | None, fixed, worlds, tests, probe, rule: str, backend: str,
              codegen: str) -> dict:
    """The rate-trained twin of a spiking-trained seed (issue 19, item 5): the headline
    learners (stage 1; stage 2 and table 5.1's stage 3 in both regions) trained on the rate
    realisation by ``rule`` (r-stdp: its mean field) on `run`'s streams, with its probes
    (``probe``: they draw from the grasp learner's generator), tested on ``backend`` on the
    table's placements ``tests`` and world seeds. Trained by the rate-outstar rule it is
    `run`'s own rate-trained table. Returns {"<region>.<action>": [success per test]}."""
    train = ("rate", rule, codegen)
    stage1 = _stage1(seed, cfg, world, fixed, train)
    gl_r = _stage2(stage1, seed, "restricted", cfg["grasp_attempts"], _probe_every(cfg, probe, []), config=fixed,
                   train=train)
    gl_f = _stage2(stage1, seed, "full", cfg["full_grasp_attempts"], config=fixed, train=train)
    main = _causative(gl_r, train)
    _stage3_restricted(((main, [], []),), worlds, SeedTree(seed), cfg, probe)
    full = _causative(gl_f, train)
    train_causative(full, worlds, SeedTree(seed).child("stage3_full"), cfg["full_causative_attempts"], "full")
    out = {}
    for reg, L, base in (("restricted", main, 10_000), ("full", full, 20_000)):
        L.set_backend(backend, codegen)
        out.update(_outcomes(reg, evaluate_causative(L, worlds, tests[reg], base)))
    return out


def _outcomes(region: str, results: dict) -> dict:
    """{"<region>.<action>": [success of each test, in test order]} from `evaluate_causative`'s
    {kind: rows}: what `_agreement` pairs, test by test."""
    return {f"{region}.{ACTION[kind]}": [bool(r["success"]) for r in rows] for kind, rows in results.items()}


def _agreement(per_seed: list) -> dict:
    """``agreement`` (issue 19, item 5): per table and action ("restricted.squash", ...), the
    spiking-trained learners' test successes (``table_outcomes``) beside their rate-trained
    twin's (``rate_trained_twin``, the same placements), by `_common.agreement`; empty
    without a twin (rate training)."""
    if not all(r.get("rate_trained_twin") for r in per_seed):
        return {}
    return {"agreement": {k: _common.agreement([r["table_outcomes"][k] for r in per_seed],
                                               [r["rate_trained_twin"][k] for r in per_seed])
                          for k in per_seed[0]["rate_trained_twin"]}}


def _rate_stat(per_seed, region_path, key) -> dict:
    succ, tri = [], []
    for r in per_seed:
        d = r
        for k in region_path:
            d = d[k]
        n = d["trials"][key] if key in d["trials"] else sum(d["trials"].values())
        succ.append(int(round(d[key] * n)))
        tri.append(n)
    return pooled_rate(succ, tri)


def _fig_success_vs_attempts(result: dict, out: pathlib.Path, plt, atomic_savefig):
    """The figure to look at first: per object, the rolling success of the afforded action
    over stage-3 training attempts (``curves["positive"]``, the main agent, restricted
    area), every seed, each seed's table-5.1 test success (restricted, ``table``) at its
    last attempt, and the thesis's table 5.1 number as a line."""
    per_seed = result["per_seed"]
    thesis = result.get("thesis", THESIS)["restricted"]
    fig, axs = plt.subplots(1, 3, figsize=(10.5, 3.6), sharey=True)
    for ax, kind in zip(axs, KINDS):
        act = ACTION[kind]
        for k, r in enumerate(per_seed):
            c = r["curves"]["positive"][kind]
            col = f"C{k % 10}"
            ax.plot(c["attempt"], c["success"], color=col, lw=1, alpha=0.8, label=f"seed {r['seed']}")
            t = r["table"]["restricted"]
            last = c["attempt"][-1] if c["attempt"] else 0
            ax.plot([last], [t[act]], "D", color=col, mec="k", ms=6,
                    label=f"test, {t['trials'][act]} trials (each seed)" if k == 0 else None)
        ax.axhline(thesis[act], color="k", ls="--", lw=1, label="thesis (table 5.1, restricted)")
        ax.text(0.01, thesis[act] + 0.01, f"thesis {100 * thesis[act]:.1f}%", transform=ax.get_yaxis_transform(),
                fontsize=7, va="bottom")
        ax.set_title(f"{kind}: {act}", fontsize=9)
        ax.set_xlabel("stage-3 training attempt (all objects)")
        ax.set_ylim(0, 1.08)
        ax.set_xlim(left=0)
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("success of the afforded action")
    h, lab = axs[0].get_legend_handles_labels()
    fig.legend(h, lab, fontsize=7, loc="lower center", ncol=min(len(lab), 6), frameon=False, bbox_to_anchor=(0.5, 0.04))
    w = max(1, result["config"].get("window", 150) // 3)
    fig.suptitle(f"Causative actions: success vs attempts (restricted area, {result['config']['backend']} tests, "
                 f"{len(per_seed)} seeds)", fontsize=10)
    fig.text(0.01, 0.005, f"training: rolling mean over the last {w} presentations of that object (the agent "
             "chooses its plan); test: table 5.1's trials, no exploration", fontsize=6.5, color="0.3")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    path = atomic_savefig(fig, out / "success_vs_attempts.png", dpi=120)
    plt.close(fig)
    return path


def plot(result: dict, out) -> list:
    """Table 5.1, the learning curves, the transition and the ablation, after the success
    overview (first); returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    out = pathlib.Path(out)
    paths = [_fig_success_vs_attempts(result, out, plt, atomic_savefig)]
    m = result["measured"]
    # table 5.1 bars
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    acts = ["grasp", "squash", "bend"]
    x = np.arange(3)
    ax.bar(x - 0.27, [THESIS["restricted"][a] for a in acts], 0.25, label="thesis (restricted)", color="0.7")
    for j, (reg, col) in enumerate((("restricted", "C0"), ("full", "C1"))):
        mean = [m[reg][a] for a in acts]
        lo = [m[reg]["stats"][a]["ci_low"] for a in acts]
        hi = [m[reg]["stats"][a]["ci_high"] for a in acts]
        err = [np.clip(np.array(mean) - np.array(lo), 0, None), np.clip(np.array(hi) - np.array(mean), 0, None)]
        ax.bar(x + (j * 0.27), mean, 0.25, yerr=err, capsize=3, label=f"measured ({reg})", color=col)
    ax.set_xticks(x, acts)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success (30 tests / object / seed)")
    ax.set_title(f"Table 5.1: causative actions ({result['config']['backend']}, {len(result['seeds'])} seeds)")
    ax.legend(fontsize=7, loc="lower right")
    paths.append(atomic_savefig(fig, out / "table5_1.png"))
    plt.close(fig)
    # learning curves, positive vs signed
    fig, axs = plt.subplots(1, 3, figsize=(10, 3.2), sharey=True)
    for ax, kind in zip(axs, KINDS):
        for mode, col in (("positive", "C0"), ("signed", "C3")):
            for i, r in enumerate(result["per_seed"]):
                c = r["curves"][mode][kind]
                ax.plot(c["attempt"], c["success"], color=col, alpha=0.5, lw=1, label=mode if i == 0 else None)
        ax.set_title(f"{kind}: {ACTION[kind]}")
        ax.set_xlabel("stage-3 attempt")
    axs[0].set_ylabel("rolling success of the afforded action")
    axs[0].legend(fontsize=7)
    paths.append(atomic_savefig(fig, out / "learning_curves_rpe.png"))
    plt.close(fig)
    # transition
    fig, ax = plt.subplots(figsize=(6, 3.4))
    for i, r in enumerate(result["per_seed"]):
        t = r["transition"]
        pts = t["stage2_probe"] + t["stage3_probe"]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, color="C0", alpha=0.6,
                label="forced grasp test (10 tubes), stage 2 consolidated" if i == 0 else None)
        if t.get("stage3_probe_grasp_learning"):
            pts = t["stage2_probe"][-1:] + t["stage3_probe_grasp_learning"]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "s--", ms=3, color="C3", alpha=0.6,
                    label="the same, grasp learning going on in stage 3" if i == 0 else None)
        c = r["curves"]["positive"]["tube"]
        ax.plot(np.array(c["attempt"]) + t["stage2_attempts"], c["success"], color="C2", alpha=0.6, lw=1,
                label="tube presentations: grasped (own choice)" if i == 0 else None)
    ax.axvline(result["per_seed"][0]["transition"]["stage2_attempts"], color="k", ls="--", lw=0.8)
    ax.set_xlabel("attempt (stage 2, then stage 3)")
    ax.set_ylabel("stable-grasp success")
    ax.set_title("Grasp -> causative transition (§7.3.2)")
    ax.legend(fontsize=7)
    paths.append(atomic_savefig(fig, out / "transition.png"))
    plt.close(fig)
    # ablation
    fig, ax = plt.subplots(figsize=(6, 3.4))
    keys = ["grasp", "squash", "bend", "choice_accuracy"]
    for j, (g, col) in enumerate((("gate_on", "C0"), ("gate_off", "C3"))):
        ax.bar(np.arange(4) + 0.38 * j, [m["ablation"][g][k] for k in keys], 0.36, color=col, label=g.replace("_", " "))
    ax.set_xticks(np.arange(4) + 0.19, keys)
    ax.set_ylim(0, 1.05)
    ax.set_title("Attention ablation: distractor poked during training (rate twin tests)")
    ax.legend(fontsize=7)
    paths.append(atomic_savefig(fig, out / "attention_ablation.png"))
    plt.close(fig)
    sw = m.get("attention", {}).get("gain_sweep")
    if sw:
        fig, ax = plt.subplots(figsize=(5, 3.4))
        g = [d["unattended_gain"] for d in sw]
        for a, col in (("squash", "C0"), ("bend", "C1"), ("effects", "k")):
            y = [d[a] for d in sw]
            lo = [d["stats"][a]["ci_low"] for d in sw]
            hi = [d["stats"][a]["ci_high"] for d in sw]
            ax.errorbar(g, y, yerr=[np.clip(np.subtract(y, lo), 0, None), np.clip(np.subtract(hi, y), 0, None)],
                        marker="o", capsize=3, color=col, label=a if a != "effects" else "squash and bend")
        ax.set_xlabel("unattended gain of the attention field (0: gate on, 1: open)")
        ax.set_ylabel("test success (rate twin)")
        ax.set_ylim(0, 1.05)
        ax.set_title("Same-kind distractor beside the target", fontsize=9)
        ax.legend(fontsize=7)
        paths.append(atomic_savefig(fig, out / "attention_gain_sweep.png"))
        plt.close(fig)
    return paths


CONSTANT_MODES = ("constant_mode_0", "constant_mode_1")


def _add_best_constant(per_seed) -> tuple:
    """Per seed, region and action, the best constant (``constant_plan_best``): the mean of
    the learned plans or one of their two modes (`_mode_plans`), whichever succeeded more on
    that seed's tests. Added in place beside the others; returns the baseline keys every seed
    has (seeds saved before the modes were measured have the mean only)."""
    keys = ["learned_forced", "random_plan", "constant_plan", "touch_only", "untrained"]
    holders = [r["baselines"] for r in per_seed] + [r["varied"]["baselines"] for r in per_seed if r.get("varied")]
    if holders and all(m in b[reg] for b in holders for reg in b for m in CONSTANT_MODES):
        for b in holders:
            for reg, d in b.items():
                best = {a: max(d[k][a] for k in ("constant_plan", *CONSTANT_MODES)) for a in ("grasp", "squash", "bend")}
                d["constant_plan_best"] = {**best, "trials": d["constant_plan"]["trials"]}
        keys += [*CONSTANT_MODES, "constant_plan_best"]
    return tuple(keys)


def _mean(per_seed, *path):
    v = []
    for r in per_seed:
        d = r
        for k in path:
            d = d[k]
        v.append(d)
    v = np.asarray(v, dtype=float)
    return float(np.mean(v[np.isfinite(v)])) if np.isfinite(v).any() else float("nan")


def main(argv=None) -> int:
    ap = _common.parser(__doc__.split("\n")[0], world=True, train=True)
    args = ap.parse_args(argv)
    _common.check_args(args)
    args.train_backend = args.train_backend or "rate"   # this study's default
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    t0 = time.perf_counter()
    fixed_world, varied_world = _common.study_worlds(args)
    per_seed = _common.run_seeds(run, seeds, args.jobs, quick=args.quick, backend=args.backend, codegen=args.codegen,
                                 progress=False, world=fixed_world, varied=varied_world,
                                 train_backend=args.train_backend, learning_rule=args.learning_rule)
    elapsed = time.perf_counter() - t0
    measured = {}
    for reg in ("restricted", "full"):
        d = {a: _mean(per_seed, "table", reg, a) for a in ("grasp", "squash", "bend")}
        d["choice_accuracy"] = _mean(per_seed, "table", reg, "choice_accuracy")
        d["execution"] = {a: _mean(per_seed, "table", reg, "execution", a) for a in ("grasp", "squash", "bend")}
        d["stats"] = {a: _rate_stat(per_seed, ("table", reg), a) for a in ("grasp", "squash", "bend")}
        measured[reg] = d
    # issue 17: the learned plans beside their baselines, forced, same placements, rate twin
    base_keys = _add_best_constant(per_seed)
    measured["baselines_fixed"] = {
        reg: {k: {**{a: _mean(per_seed, "baselines", reg, k, a) for a in ("grasp", "squash", "bend")},
                  "stats": {a: _rate_stat(per_seed, ("baselines", reg, k), a) for a in ("grasp", "squash", "bend")}}
              for k in base_keys}
        for reg in ("restricted", "full")}
    # issue 18: the varied objects' table and its baselines ("baselines": on the varied objects)
    vt = {reg: {a: _mean(per_seed, "varied", "table", reg, a) for a in ("grasp", "squash", "bend", "choice_accuracy")}
          for reg in ("restricted", "full")}
    for reg in ("restricted", "full"):
        vt[reg]["stats"] = {a: _rate_stat(per_seed, ("varied", "table", reg), a) for a in ("grasp", "squash", "bend")}
    measured["varied"] = {**{a: vt["restricted"][a] for a in ("grasp", "squash", "bend")}, **vt,
                          "world": varied_world["variation"]}
    measured["baselines"] = {
        reg: {k: {**{a: _mean(per_seed, "varied", "baselines", reg, k, a) for a in ("grasp", "squash", "bend")},
                  "stats": {a: _rate_stat(per_seed, ("varied", "baselines", reg, k), a)
                            for a in ("grasp", "squash", "bend")}}
              for k in base_keys}
        for reg in ("restricted", "full")}
    measured["varied"]["constant_gap"] = {
        reg: {a: measured["baselines"][reg]["learned_forced"][a] - measured["baselines"][reg]["constant_plan"][a]
              for a in ("squash", "bend")} for reg in ("restricted", "full")}
    if "constant_plan_best" in base_keys:   # the gap to the best constant (mean or a mode), per seed
        measured["varied"]["constant_gap_best"] = {
            reg: {a: measured["baselines"][reg]["learned_forced"][a] - measured["baselines"][reg]["constant_plan_best"][a]
                  for a in ("squash", "bend")} for reg in ("restricted", "full")}
    measured["dopamine"] = {mode: {**{a: _mean(per_seed, "rate_twin", mode, a) for a in ("grasp", "squash", "bend")},
                                   "choice_accuracy": _mean(per_seed, "rate_twin", mode, "choice_accuracy"),
                                   "final_training_success": _mean(per_seed, "final_training_success", mode)}
                            for mode in ("positive", "signed")}
    measured["posture"] = {
        "no_posture_stage": {**{a: _mean(per_seed, "rate_twin", "no_posture", a) for a in ("grasp", "squash", "bend")},
                             "choice_accuracy": _mean(per_seed, "rate_twin", "no_posture", "choice_accuracy")},
        "squash_plans_elbow_up": _mean(per_seed, "posture", "squash_plans_elbow_up"),
        "bend_plans_elbow_up": _mean(per_seed, "posture", "bend_plans_elbow_up"),
    }
    # issue 17 item 4: F1's branch change is an innate synergy (generic: current posture,
    # target posture, joint limits); its ablation is the map without the posture stage, every
    # plan on the reach goal's branch, beside the learned result, both on the rate twin
    measured["ablations"] = {"no_branch_change": {
        "what": "the causative map without its posture stage (CausativeMapParams(posture=False)): every plan "
                "runs on the reach goal's arm branch, F1's branch-change synergy (posture_route) never runs; "
                "the same stage-2 learner, attempts and test placements as 'learned' (rate twin)",
        "learned": {**{a: _mean(per_seed, "rate_twin", "positive", a) for a in ("grasp", "squash", "bend")},
                    "choice_accuracy": _mean(per_seed, "rate_twin", "positive", "choice_accuracy"),
                    "final_training_success": _mean(per_seed, "final_training_success", "positive"),
                    "stats": {a: _rate_stat(per_seed, ("rate_twin", "positive"), a) for a in ("grasp", "squash", "bend")}},
        "without_synergy": {**{a: _mean(per_seed, "rate_twin", "no_posture", a) for a in ("grasp", "squash", "bend")},
                            "choice_accuracy": _mean(per_seed, "rate_twin", "no_posture", "choice_accuracy"),
                            "final_training_success": _mean(per_seed, "final_training_success", "no_posture"),
                            "stats": {a: _rate_stat(per_seed, ("rate_twin", "no_posture"), a)
                                      for a in ("grasp", "squash", "bend")}},
        "learned_plans_elbow_up": {"squash": _mean(per_seed, "posture", "squash_plans_elbow_up"),
                                   "bend": _mean(per_seed, "posture", "bend_plans_elbow_up")}}}
    measured["ablation"] = {g: {**{a: _mean(per_seed, "ablation", g, "test", a) for a in ("grasp", "squash", "bend")},
                                "choice_accuracy": _mean(per_seed, "ablation", g, "test", "choice_accuracy"),
                                "fraction_learned_from_unattended": _mean(per_seed, "ablation", g, "learned",
                                                                          "fraction_unattended")}
                            for g in ("gate_on", "gate_off")}
    sweep = _gain_sweep(per_seed)
    eff = [d["effects"] for d in sweep]
    measured["attention"] = {
        "what": "a same-kind distractor ('<kind>_2') beside the target (<= %.2f m), poked as in the ablation; "
                "stage 3 (rate twin) at each unattended gain of the spatial attention field on STS -> PF; "
                "tests: table 5.1's restricted placements without a distractor, rate twin. Gain 0 is the gate "
                "on, gain 1 the gate open (CausativeParams(gate=False) gives every site gain 1)" % BESIDE,
        "gain_sweep": sweep,
        "same_kind": {"gate_on": sweep[0], "gate_off": sweep[-1],
                      "difference_effects": sweep[0]["effects"] - sweep[-1]["effects"]},
        "monotone": bool(all(a >= b - 1e-12 for a, b in zip(eff, eff[1:])))}
    tr = [r["transition"] for r in per_seed]
    measured["transition"] = {
        "forced_grasp_end_of_stage2": float(np.mean([t["stage2_probe"][-1][1] for t in tr if t["stage2_probe"]])),
        "forced_grasp_end_of_stage3": float(np.mean([t["stage3_probe"][-1][1] for t in tr if t["stage3_probe"]])),
        "forced_grasp_end_of_stage3_grasp_learning": float(np.mean(
            [t["stage3_probe_grasp_learning"][-1][1] for t in tr if t["stage3_probe_grasp_learning"]])),
        "forced_grasp_min_over_stage3_grasp_learning": float(np.mean(
            [min(p[1] for p in t["stage3_probe_grasp_learning"]) for t in tr if t["stage3_probe_grasp_learning"]])),
        "table_with_grasp_learning": {a: _mean(per_seed, "rate_twin", "grasp_learning", a) for a in ("grasp", "squash", "bend")},
        "tube_presentations_grasped_first_fifth_of_stage3": float(np.mean([t["tube_trials_stage3_first"] for t in tr])),
        "tube_presentations_grasped_last_fifth_of_stage3": float(np.mean([t["tube_trials_stage3_last"] for t in tr])),
    }
    measured.update(_agreement(per_seed))   # spiking-trained beside the rate-trained twin (issue 19 item 5)
    config = {"backend": args.backend, "codegen": args.codegen, "quick": args.quick, "jobs": args.jobs,
              **_config(args.quick), "training_backend": args.train_backend, "world": fixed_world,
              "varied_world": varied_world, "params": {k: v for k, v in CausativeParams().__dict__.items()},
              "map_params": asdict(CausativeMapParams(learning_rule=args.learning_rule)),
              "train_backend": args.train_backend, "learning_rule": args.learning_rule,
              "stage2": {"grasp": {k: v for k, v in STAGE2_PARAMS.__dict__.items() if k != "move"},
                         "f5": asdict(replace(STAGE2_F5_PARAMS, learning_rule=args.learning_rule))}}
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    out = pathlib.Path(args.out) / NAME
    _common.write_result(out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                         per_seed=per_seed, elapsed_s=elapsed, placement_streams=PLACEMENT_STREAMS)
    plot(result, out)
    n = len(seeds) * _config(args.quick)["test_trials"]
    rows = []
    for reg in ("restricted", "full"):
        for a in ("grasp", "squash", "bend"):
            t = f"{100 * THESIS['restricted'][a]:.1f}%" if reg == "restricted" else "-"
            rows.append((f"{reg}: {a} ({n} tests)", t, _common.fmt_rate(measured[reg]["stats"][a])
                         + f"; execution given the right choice {100 * measured[reg]['execution'][a]:.1f}%"))
        rows.append((f"{reg}: choice accuracy", "-", f"{100 * measured[reg]['choice_accuracy']:.1f}%"))
    for label, key in (("fixed", "baselines_fixed"), ("varied", "baselines")):
        for reg in ("restricted", "full"):
            if label == "varied":
                v = measured["varied"][reg]
                rows.append((f"varied objects, {reg}: grasp / squash / bend ({args.backend})", "-",
                             " / ".join(_common.fmt_rate(v["stats"][a]) for a in ("grasp", "squash", "bend"))))
            for k in ("learned_forced", "constant_plan", "constant_plan_best", "random_plan", "touch_only", "untrained"):
                if k not in measured[key][reg]:
                    continue
                d = measured[key][reg][k]
                rows.append((f"{label} {reg}, forced plan: {k.replace('_', ' ')} (rate twin)", "-",
                             f"grasp {100 * d['grasp']:.1f}% squash {100 * d['squash']:.1f}% bend {100 * d['bend']:.1f}%"))
    for mode in ("positive", "signed"):
        d = measured["dopamine"][mode]
        rows.append((f"dopamine {mode} (rate twin)", "-", f"grasp {100 * d['grasp']:.1f}% squash {100 * d['squash']:.1f}% "
                     f"bend {100 * d['bend']:.1f}% choice {100 * d['choice_accuracy']:.1f}%"))
    d = measured["ablations"]["no_branch_change"]["without_synergy"]
    rows.append(("ablation no branch change: no posture stage, no synergy (rate twin)", "-",
                 f"grasp {100 * d['grasp']:.1f}% squash {100 * d['squash']:.1f}% bend {100 * d['bend']:.1f}% "
                 f"choice {100 * d['choice_accuracy']:.1f}%; the posture agent's stored plans elbow-up: squash "
                 f"{100 * measured['posture']['squash_plans_elbow_up']:.0f}%, bend "
                 f"{100 * measured['posture']['bend_plans_elbow_up']:.0f}%"))
    for g in ("gate_on", "gate_off"):
        d = measured["ablation"][g]
        rows.append((f"distractor, {g} (rate twin)", "-", f"grasp {100 * d['grasp']:.1f}% squash {100 * d['squash']:.1f}% "
                     f"bend {100 * d['bend']:.1f}% choice {100 * d['choice_accuracy']:.1f}%; plans learned from "
                     f"unattended effects {100 * d['fraction_learned_from_unattended']:.1f}%"))
    for d in measured["attention"]["gain_sweep"]:
        rows.append((f"same-kind distractor, unattended gain {d['unattended_gain']:g} (rate twin)", "-",
                     f"squash {_common.fmt_rate(d['stats']['squash'])} bend {_common.fmt_rate(d['stats']['bend'])} "
                     f"grasp {100 * d['grasp']:.1f}%; plans learned from unattended effects "
                     f"{100 * d['fraction_learned_from_unattended']:.1f}%"))
    t = measured["transition"]
    rows.append(("forced grasp, end of stage 2 -> 3", "drop (qualitative)",
                 f"{100 * t['forced_grasp_end_of_stage2']:.1f}% -> {100 * t['forced_grasp_end_of_stage3']:.1f}% "
                 f"(stage 2 consolidated); with grasp learning going on -> "
                 f"{100 * t['forced_grasp_end_of_stage3_grasp_learning']:.1f}% (lowest "
                 f"{100 * t['forced_grasp_min_over_stage3_grasp_learning']:.1f}%), table 5.1 on the rate twin "
                 f"{100 * t['table_with_grasp_learning']['grasp']:.1f} / {100 * t['table_with_grasp_learning']['squash']:.1f}"
                 f" / {100 * t['table_with_grasp_learning']['bend']:.1f}%"))
    rows.append(("tube presentations grasped, stage 3 first -> last fifth", "drop (qualitative)",
                 f"{100 * t['tube_presentations_grasped_first_fifth_of_stage3']:.1f}% -> "
                 f"{100 * t['tube_presentations_grasped_last_fifth_of_stage3']:.1f}%"))
    for k, v in measured.get("agreement", {}).items():
        rows.append((f"agreement {k}: spiking-trained / rate-trained twin ({args.backend} tests)", "-",
                     _common.fmt_agreement(v)))
    _common.print_table(rows, f"Causative actions (thesis table 5.1), {args.train_backend}-trained by "
                              f"{args.learning_rule}, {args.backend} tests, seeds {seeds[0]}-{seeds[-1]}, "
                              f"{elapsed:.0f} s wall")
    return 0


if __name__ == "__main__":
    _common.script(main)
