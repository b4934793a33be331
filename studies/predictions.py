"""Neural predictions of the model (thesis §7.4; ch. 2: §2.2, Tunik et al. 2005).

**A. What the areas do during grasp, squash and bend (§7.4).** The thesis predicts that the
action-recognition pathway (STS, inferior parietal PF) is active differently when the agent
squashes or bends than when it grasps. Each action is executed many times (seeds x trials,
>= 30 correct trials per action in the reported run) while the agent's circuits observe and
are recorded (``studies/_executors.py``): STS, PF and F5m (the recognition pathway, attention
on the acted-on object), the F2/F4 reach map's planning window on the agent's own goal for the
object, and F1's setpoint. The study reports, as an experimenter would compare with imaging:

- per-area population rates (Hz per neuron) in the window -0.5 .. +1.0 s around the event's
  onset (the world's grasp / squash / bend; one object on the table), per action, with
  Student-t 95 % intervals, and the differences squash - grasp, bend - grasp, squash - bend
  with Welch 95 % intervals ("univariate": what a voxel summing the area would see);
- cross-validated decoding of the action from each area's activity (nearest-centroid on
  z-scored features, stratified 5-fold, repeated; "multivariate", MVPA-like): from the
  per-neuron pattern and from the population mean alone, with Wilson intervals over the
  held-out predictions and chance = 1/3;
- time courses aligned to movement onset and to the event's onset (bars with CIs per area
  and time courses: ``fig_rates_bars.png``, ``fig_decoding.png``, ``fig_timecourses.png``).

F2/F4 runs only in its planning window before movement onset (stage 1: the goal is planned
once); F1's setpoint is a rate-level signal (rad), set by the executor. F5's perturbation
and causative maps (trained in the trained agent) are not recorded by this study.

**B. Reach with a perturbation (Tunik et al. 2005, ch. 2).** The object is displaced by
``displacement_m`` at movement onset (Tunik et al. rotated it at onset; TMS over aIPS then
disrupted the online correction of the grasp). Three conditions of the trained stage-1
reach, same placements: *control* (the object at its final place from the start); *no
update* (the model as built: V1 keeps seeing the object, but F2/F4's goal was planned once
before onset, so F1's setpoint never changes); *online update* (an extension: V1 re-perceives
the attended centroid every ``sample_s``, and when it has moved F2/F4 re-plans -- one
planning window of latency -- and F1 takes the new goal: the aIPS-like online loop the model
lacks). Reported: touch success per condition (Wilson), time to touch, closest approach, and
the time courses of V1's centroid, F2/F4's goal (as a hand position) and the hand.

The executor is recorded in the JSON (``--agent``): ``scripted`` (worlds/plans.py: grasp,
squash, bend down / up alternately) or ``trained`` -- the stage-3 causative agent
(`neurocausal.causative`, trained on the rate twin as in ``studies/causative_actions.py``),
shown the tube, the squashable or the lever in the restricted area; a trial is correct when
it chose the afforded action and caused its event. ``auto`` takes the trained agent when
it is available. The first seed also writes one probed episode per action
(``probe_<action>.npz`` and figures: `neurocausal.probe.probe_episode`).

    python studies/predictions.py --seeds 4 --out docs/results/predictions      # spiking
    python studies/predictions.py --quick --backend rate --seeds 1 --out /tmp/q
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402
import _executors as X  # noqa: E402

from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.io import atomic_write_bytes  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import mean_ci, wilson_ci  # noqa: E402

NAME = "predictions"
THESIS = {
    "prediction_7_4": "STS and PF are active differently when the agent squashes or bends than when it grasps",
    "tunik_2005": "aIPS updates the grasp goal online when the object is perturbed at movement onset "
                  "(TMS over aIPS disrupts the correction)",
    "source": "thesis §7.4; §2.2 (Tunik et al. 2005)",
}
ACTIONS = ("grasp", "squash", "bend")
PLANS_OF = {"grasp": ("grasp",), "squash": ("squash",), "bend": ("bend_down", "bend_up")}
AREAS = ("STS", "PF", "F5m", "F2/F4", "F1")
RECOGNITION = ("STS", "PF", "F5m")
BIN = 0.01                 # s, the recognition pathway's bins
ONSET_GRID = np.arange(0.0, 4.0, BIN) + BIN / 2     # s after movement onset
EVENT_GRID = np.arange(-1.0, 1.0, BIN) + BIN / 2    # s around the event's onset
F1_TIMES = np.arange(0.0, 3.0, 0.25)                # s, F1 setpoint features
EVENT_WINDOW = (-0.5, 1.0)   # s around the event's onset: the window of the rates compared and decoded


def _config(quick: bool) -> dict:
    if quick:
        return {"touch_events": 20, "correct_per_action": 2, "max_attempts_per_action": 12, "folds": 2,
                "repeats": 1, "perturbation_trials": 3, "displacement_m": 0.10, "sample_s": 0.04}
    return {"touch_events": 100, "correct_per_action": 8, "max_attempts_per_action": 60, "folds": 5,
            "repeats": 10, "perturbation_trials": 12, "displacement_m": 0.10, "sample_s": 0.04}


# ---------------------------------------------------------------------------------------------
# A. per-area activity during grasp / squash / bend
# ---------------------------------------------------------------------------------------------
def _on_grid(t, x, grid):
    """x (T, ...) sampled at bin centres t, read at ``grid`` (NaN outside)."""
    out = np.full((len(grid),) + x.shape[1:], np.nan)
    if len(t) == 0:
        return out
    t = np.asarray(t, float)
    half = 0.5 * (t[1] - t[0]) if len(t) > 1 else BIN / 2
    idx = np.clip(np.searchsorted(t, grid), 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    idx = np.where(np.abs(t[prev] - grid) < np.abs(t[idx] - grid), prev, idx)
    ok = (grid >= t[0] - half) & (grid <= t[-1] + half)
    out[ok] = x[idx[ok]]
    return out


def trial_features(tr) -> dict:
    """What one trial contributes: per area the per-neuron mean rate over the execution window
    (movement onset to the end of the observation), the population rate time courses aligned to
    movement onset and to the event's onset, and the same for F2/F4 and F1."""
    r = tr.recognition
    ep = tr.episode
    ev = [e for e in ep.events if e["object"] == tr.target and e["kind"] == tr.verb]
    t_event = float(ev[0]["time"]) if ev else float("nan")
    f = {"action": tr.verb, "plan": tr.plan, "effect": bool(tr.effect), "t_event": t_event,
         "t_end": float(r.t_end), "placement": [float(v) for v in ep.placement], "pattern": {}, "mean": {},
         "onset_tc": {}, "event_tc": {}}
    # the same window for every action: -0.5 .. +1.0 s around the event (the episodes differ
    # in length, so a mean over the whole episode would compare durations, not activity)
    win = (r.t >= t_event + EVENT_WINDOW[0]) & (r.t < t_event + EVENT_WINDOW[1])
    if not win.any():
        win = r.t >= 0
    for a in RECOGNITION:
        x = np.asarray(r.rates[a], dtype=float)            # (T, n) Hz
        f["pattern"][a] = x[win].mean(axis=0)
        pop = x.mean(axis=1)
        f["mean"][a] = float(pop[win].mean())
        f["onset_tc"][a] = _on_grid(r.t, pop, ONSET_GRID)
        f["event_tc"][a] = _on_grid(r.t - t_event, pop, EVENT_GRID) if np.isfinite(t_event) else \
            np.full(len(EVENT_GRID), np.nan)
    # F2/F4: the planning window before movement onset (-0.2 .. 0 s)
    act = np.asarray(tr.f2f4_activity if tr.f2f4_activity is not None else np.zeros(1), dtype=float)
    if tr.f2f4 is not None:      # spiking: spike counts of the window -> Hz per neuron
        act = act / X.PLANNING_WINDOW
    f["pattern"]["F2/F4"] = act
    f["mean"]["F2/F4"] = float(act.mean())
    # F1: the setpoint (rad) at fixed times after onset (held after the episode ended)
    sp = tr.setpoint
    ts, q = np.asarray(sp["t"]), np.asarray(sp["setpoint"])
    k = np.clip(np.searchsorted(ts, F1_TIMES), 0, len(ts) - 1)
    f["pattern"]["F1"] = q[k].ravel()
    # path length of the setpoint, rad, from the posture at movement onset (the first goal
    # jump counts: the trained agent's F1 steps to its goals, the scripted plans ramp)
    q_all = np.vstack([np.asarray(sp["q"])[:1], q]) if len(q) else q
    f["mean"]["F1"] = float(np.linalg.norm(np.diff(q_all, axis=0), axis=1).sum())
    f["f1_tc"] = _on_grid(ts, q, ONSET_GRID)
    return f


TARGET_OF = {"grasp": "tube", "squash": "squashable", "bend": "lever"}


def _one_trial(action: str, j: int, k: int, worlds: dict, wseeds, agent, rec, gate, spiking: bool, learner=None):
    from neurocausal.worlds import World

    if learner is not None:      # the trained agent chooses its plan on the object that affords the action
        target = TARGET_OF[action]
        world = worlds.setdefault(target, World(objects=(target,)))
        return X.execute_trained(learner, world, target, seed=int(wseeds.int_seed(f"{action}/{j}")), attempt=k,
                                 spiking=spiking)
    plans = PLANS_OF[action]
    plan = plans[j % len(plans)]
    target = X.ACTIONS[plan][1]
    world = worlds.setdefault(target, World(objects=(target,)))
    return X.execute(plan, world, agent, rec, gate, seed=int(wseeds.int_seed(f"{action}/{j}")), attempt=k,
                     spiking=spiking)


def run_actions(seed: int, cfg: dict, agent, rec, gate, spiking: bool, learner=None) -> tuple[list, list]:
    """Execute each action until ``correct_per_action`` trials produced its event on the
    target (or the attempt budget); returns (features of correct trials, every trial's summary).
    With the trained agent (``learner``) a trial is correct when it chose the action on the
    object that affords it and caused its event."""
    # One object on the table, the acted-on one (an imaging experiment's design; in the
    # three-object scene the scripted squash hits the other objects in ~70 % of placements).
    worlds = {}
    wseeds = SeedTree(seed).child("prediction_worlds")
    feats, summaries = [], []
    k = 0
    for action in ACTIONS:
        correct = 0
        for j in range(cfg["max_attempts_per_action"]):
            if correct >= cfg["correct_per_action"]:
                break
            tr = _one_trial(action, j, k, worlds, wseeds, agent, rec, gate, spiking, learner)
            k += 1
            if tr.episode.outcome == "PHYSICS_ERROR":
                continue
            s = tr.summary()
            s["action"] = action
            s["reports"] = [{"kind": x["kind"], "object": x["object"], "onset": round(float(x["onset"]), 3),
                             "attended": bool(x["attended"]), "strength": round(float(x["strength"]), 3)}
                            for x in tr.recognition.reports]
            summaries.append(s)
            if tr.effect and tr.verb == action:
                correct += 1
                feats.append(trial_features(tr))
    return feats, summaries


def welch_diff(a, b, confidence: float = 0.95) -> dict:
    """Difference of means a - b with the Welch t interval."""
    from scipy.stats import t as student

    a, b = np.asarray(a, float), np.asarray(b, float)
    d = float(a.mean() - b.mean())
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = float(np.sqrt(va + vb))
    if se == 0:
        return {"diff": d, "ci_low": d, "ci_high": d, "se": 0.0, "df": float("nan")}
    df = float((va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1)))
    h = float(student.ppf(0.5 + confidence / 2, df)) * se
    return {"diff": d, "ci_low": d - h, "ci_high": d + h, "se": se, "df": df}


def nearest_centroid_cv(X_, y, folds: int, repeats: int, rng: np.random.Generator) -> dict:
    """Cross-validated nearest-centroid decoding (features z-scored on the training folds).

    Stratified ``folds``-fold, ``repeats`` times with new random splits. Returns the accuracy
    over every held-out prediction (with a Wilson interval over the predictions of one
    repeat, the number of independent trials), the mean over repeats, and the confusion
    matrix summed over repeats (rows: true action, columns: decoded).
    """
    X_ = np.asarray(X_, float)
    y = np.asarray(y)
    classes = sorted(set(y.tolist()), key=list(ACTIONS).index)
    yi = np.array([classes.index(v) for v in y])
    n = len(y)
    conf = np.zeros((len(classes), len(classes)), int)
    accs = []
    for _ in range(repeats):
        fold_of = np.empty(n, int)
        for c in range(len(classes)):
            idx = np.flatnonzero(yi == c)
            rng.shuffle(idx)
            fold_of[idx] = np.arange(len(idx)) % folds
        correct = 0
        for f in range(folds):
            te, trn = fold_of == f, fold_of != f
            if not te.any() or len({*yi[trn]}) < len(classes):
                continue
            mu, sd = X_[trn].mean(axis=0), X_[trn].std(axis=0)
            sd[sd == 0] = 1.0
            Z = (X_ - mu) / sd
            cents = np.stack([Z[trn & (yi == c)].mean(axis=0) for c in range(len(classes))])
            d = ((Z[te][:, None, :] - cents[None]) ** 2).sum(axis=2)
            # ties (e.g. a silent area: every distance equal) go to a random class, not the first
            d = d + 1e-12 * rng.random(d.shape)
            pred = d.argmin(axis=1)
            for t_, p_ in zip(yi[te], pred):
                conf[t_, p_] += 1
            correct += int((pred == yi[te]).sum())
        accs.append(correct / n)
    acc = float(np.trace(conf) / conf.sum()) if conf.sum() else float("nan")
    k1 = int(round(np.mean(accs) * n))
    lo, hi = wilson_ci(k1, n)
    return {"accuracy": acc, "accuracy_repeats": mean_ci(accs, bounds=(0.0, 1.0)), "wilson_low": lo, "wilson_high": hi,
            "trials": n, "chance": 1.0 / len(classes), "classes": classes, "confusion": conf.tolist()}


def analyse(feats: list, cfg: dict, seed: int = 0) -> dict:
    by = {a: [f for f in feats if f["action"] == a] for a in ACTIONS}
    out = {"trials_per_action": {a: len(v) for a, v in by.items()}, "rates": {}, "differences": {}, "decoding": {}}
    if any(len(v) < 2 for v in by.values()):
        out["note"] = "fewer than 2 correct trials of some action: no statistics"
        return out
    rng = SeedTree(seed).rng("decoding")
    y = [f["action"] for f in feats]
    for a in AREAS:
        out["rates"][a] = {act: mean_ci([f["mean"][a] for f in by[act]], bounds=(0.0, None)) for act in ACTIONS}
        out["differences"][a] = {f"{p}-{q}": welch_diff([f["mean"][a] for f in by[p]], [f["mean"][a] for f in by[q]])
                                 for p, q in (("squash", "grasp"), ("bend", "grasp"), ("squash", "bend"))}
        pattern = np.stack([f["pattern"][a] for f in feats])
        mean = np.array([[f["mean"][a]] for f in feats])
        out["decoding"][a] = {
            "pattern": nearest_centroid_cv(pattern, y, cfg["folds"], cfg["repeats"], rng),
            "population_mean": nearest_centroid_cv(mean, y, cfg["folds"], cfg["repeats"], rng),
            "n_features": int(pattern.shape[1])}
    # a control for F2/F4: how well the object's placement alone decodes the action
    place = np.array([f["placement"] for f in feats])
    out["decoding"]["placement (control)"] = {
        "pattern": nearest_centroid_cv(place, y, cfg["folds"], cfg["repeats"], rng), "n_features": 2}
    out["units"] = {"STS": "Hz per neuron", "PF": "Hz per neuron", "F5m": "Hz per neuron",
                    "F2/F4": "Hz per neuron in the planning window (spiking) / rate units (rate twin)",
                    "F1": "path length of the setpoint, rad (rate-level signal)"}
    return out


# ---------------------------------------------------------------------------------------------
# B. reach with a perturbation at movement onset (Tunik et al. 2005)
# ---------------------------------------------------------------------------------------------
class OnlineGoal:
    """F1's setpoint with an online loop: V1 re-perceives the attended object every
    ``sample_s``; when its centroid moved more than ``threshold`` (retinal units) from the one
    the goal was planned on, F2/F4 runs a new planning window and F1 takes the new goal after
    that window's latency. With ``update=False`` the model as built: V1 is still sampled (and
    logged) but the goal is never re-planned.

    Plugs into `neurocausal.loop.move_until_touch` as its ``motor`` (``update(world)``,
    ``setpoint()``), with ``distance=lambda w: w``.
    """

    def __init__(self, agent, target: str, setpoint, centroid, *, update: bool, spiking: bool,
                 sample_s: float = 0.04, threshold: float = 0.03, latency: float = X.PLANNING_WINDOW):
        self.agent, self.target, self.update_goal, self.spiking = agent, target, update, spiking
        self.sp = np.asarray(setpoint, float)
        self.c_plan = np.asarray(centroid, float)
        self.sample_s, self.threshold, self.latency = sample_s, threshold, latency
        self.next_sample = 0.0
        self.pending = None
        self.log = {"t": [], "centroid": [], "goal": [], "replans": []}

    def setpoint(self):
        return self.sp.copy()

    def update(self, world) -> bool:
        t = float(world.time)
        changed = False
        if self.pending is not None and t >= self.pending[0]:
            self.sp = self.pending[1]
            self.pending = None
            changed = True
        if t >= self.next_sample - 1e-9:
            self.next_sample = t + self.sample_s
            c = np.asarray(world.percept(self.target).centroid, float)
            if (self.update_goal and self.pending is None and np.all(np.isfinite(c))
                    and np.linalg.norm(c - self.c_plan) > self.threshold):
                v1 = self.agent.brain.v1.encode(c)
                prop = self.agent.plan_reach(v1)
                if not np.isnan(prop.goal).any():
                    self.pending = (t + self.latency, self.agent.brain.f1.start(prop.goal))
                    self.c_plan = c
                    self.log["replans"].append({"t_detect": t, "t_apply": t + self.latency,
                                                "goal": prop.goal.tolist()})
            self.log["t"].append(t)
            self.log["centroid"].append(c.tolist())
            self.log["goal"].append(self.sp.tolist())
        return changed


def _displaced(world, rng, a, d):
    for _ in range(200):
        ang = rng.uniform(0, 2 * np.pi)
        b = np.asarray(a) + d * np.array([np.cos(ang), np.sin(ang)])
        if world.in_region(b[None], "full")[0]:
            return b
    return None


def run_perturbation(seed: int, cfg: dict, agent) -> dict:
    from neurocausal.loop import MoveParams, move_until_touch
    from neurocausal.training import touch_world
    from neurocausal.worlds.kinematics import forward

    world = touch_world("tube")
    rng = SeedTree(seed).rng("perturbation")
    params = MoveParams(timeout=2.5)
    trials = []
    for i in range(cfg["perturbation_trials"]):
        a = world.sample_placement(rng, "full", "tube")
        b = _displaced(world, rng, a, cfg["displacement_m"])
        if b is None:
            continue
        row = {"A": [float(v) for v in a], "B": [float(v) for v in b], "conditions": {}}
        for cond in ("control", "no_update", "online_update"):
            plan_at = b if cond == "control" else a
            world.reset(seed=int(seed * 1000 + i), options={"placements": {"tube": tuple(plan_at)}})
            centroid, v1, _ = agent.perceive(world, "tube")
            prop = agent.plan_reach(v1)
            if np.isnan(prop.goal).any():
                row["conditions"][cond] = {"silent": True, "touched": False}
                continue
            sp = agent.brain.f1.start(prop.goal)
            # the perturbation: at movement onset the tube is at B (the arm has not moved yet)
            world.reset(seed=int(seed * 1000 + i), options={"placements": {"tube": tuple(b)}})
            online = OnlineGoal(agent, "tube", sp, centroid, update=(cond == "online_update"),
                                spiking=agent.brain.backend == "spiking", sample_s=cfg["sample_s"])
            mv = move_until_touch(world, sp, "tube", params, motor=online, distance=lambda w: w, track_closest=True)
            hand = np.asarray(mv.trajectory["hand"])[:, :2]
            dist_b = np.linalg.norm(hand - np.asarray(b), axis=1)
            goals = np.asarray(online.log["goal"])
            row["conditions"][cond] = {
                "touched": bool(mv.touched), "t_touch": float(mv.touch_time) if mv.touched else None,
                "closest_m": float(mv.closest) if np.isfinite(mv.closest) else None,
                "replans": online.log["replans"],
                "t": np.asarray(mv.trajectory["t"]).round(4).tolist(),
                "hand_to_B_m": dist_b.round(4).tolist(),
                "v1_t": np.asarray(online.log["t"]).round(4).tolist(),
                "v1_centroid": np.asarray(online.log["centroid"]).round(4).tolist(),
                "goal_hand": np.array([forward(g) for g in goals]).round(4).tolist() if len(goals) else [],
                "goal_to_B_m": (np.linalg.norm(np.array([forward(g) for g in goals]) - np.asarray(b), axis=1)
                                .round(4).tolist() if len(goals) else []),
            }
        trials.append(row)
    return {"trials": trials}


def summarise_perturbation(per_seed: list) -> dict:
    out = {}
    for cond in ("control", "no_update", "online_update"):
        rows = [t["conditions"][cond] for r in per_seed for t in r["perturbation"]["trials"] if cond in t["conditions"]]
        if not rows:
            continue
        k = sum(x["touched"] for x in rows)
        lo, hi = wilson_ci(k, len(rows))
        tt = [x["t_touch"] for x in rows if x["touched"] and x["t_touch"] is not None]
        cl = [x["closest_m"] for x in rows if x.get("closest_m") is not None]
        out[cond] = {"touched": k, "trials": len(rows), "rate": k / len(rows), "wilson_low": lo, "wilson_high": hi,
                     "time_to_touch_s": mean_ci(tt, bounds=(0.0, None)) if tt else None,
                     "closest_cm_median": 100 * float(np.median(cl)) if cl else None,
                     "replanned": sum(bool(x.get("replans")) for x in rows)}
    return out


# ---------------------------------------------------------------------------------------------
def run(seed: int, quick: bool = False, backend: str = "spiking", codegen: str = "cython",
        executor: str = "scripted", probes_dir: str | None = None) -> dict:
    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    spiking = backend == "spiking"
    learner, training = None, None
    if executor == "trained":
        learner, training = X.train_causative_agent(seed, quick)
        learner.set_backend(backend, codegen)
        agent, rec, gate = learner.agent, learner.recognition, learner.gate
    else:
        agent = X.train_observer(seed, cfg["touch_events"], codegen)
        if spiking:
            agent.brain.set_backend("spiking", codegen=codegen)
        rec, gate = X.make_recognition(seeds, backend, codegen)
    t1 = time.perf_counter()
    feats, summaries = run_actions(seed, cfg, agent, rec, gate, spiking, learner)
    t2 = time.perf_counter()
    pert = run_perturbation(seed, cfg, agent)
    probes = example_probes(probes_dir, seed, agent, rec, gate, spiking, learner) if probes_dir else None
    return {"seed": seed, "backend": backend, "executor": executor, "touch_events": agent.touch_events,
            "training": training, "probes": probes,
            "realisation": {"F2/F4": agent.brain.info().get("F2/F4"), "recognition": rec.info()},
            "features": feats, "trials": summaries, "perturbation": pert,
            "train_s": round(t1 - t0, 2), "actions_s": round(t2 - t1, 2),
            "perturbation_s": round(time.perf_counter() - t2, 2), "elapsed_s": round(time.perf_counter() - t0, 2)}


def _run_with_probes(seed: int, probes_for: int, probes_dir: str, **kw) -> dict:
    return run(seed, probes_dir=probes_dir if seed == probes_for else None, **kw)


def _jsonable_features(f: dict) -> dict:
    """The per-trial record kept in the JSON: summary numbers, not the arrays (in the npz)."""
    return {k: f[k] for k in ("action", "plan", "effect", "t_event", "t_end", "placement")} | {"mean": f["mean"]}


def save_features(per_seed: list, path) -> pathlib.Path:
    """Every correct trial's arrays in one .npz: per-area patterns and time courses."""
    import io
    import json

    feats = [f for r in per_seed for f in r["features"]]
    arrays = {"onset_grid_s": ONSET_GRID, "event_grid_s": EVENT_GRID, "f1_times_s": F1_TIMES,
              "action": np.array([f["action"] for f in feats]),
              "seed": np.array([r["seed"] for r in per_seed for _ in r["features"]])}
    for a in AREAS:
        key = a.replace("/", "")
        arrays[f"pattern_{key}"] = np.stack([f["pattern"][a] for f in feats]) if feats else np.zeros((0, 0))
        arrays[f"mean_{key}"] = np.array([f["mean"][a] for f in feats])
    for a in RECOGNITION:
        arrays[f"onset_tc_{a}"] = np.stack([f["onset_tc"][a] for f in feats]) if feats else np.zeros((0, 0))
        arrays[f"event_tc_{a}"] = np.stack([f["event_tc"][a] for f in feats]) if feats else np.zeros((0, 0))
    arrays["f1_onset_tc"] = np.stack([f["f1_tc"] for f in feats]) if feats else np.zeros((0, 0, 2))
    arrays["header"] = np.array(json.dumps({"format": "neurocausal.predictions/1", "areas": list(AREAS),
                                            "units": "Hz per neuron; F1 in rad"}))
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def plot(result: dict, per_seed: list, out_dir) -> list:
    import warnings

    with warnings.catch_warnings():   # empty slices: time bins no trial of an action reached
        warnings.simplefilter("ignore", RuntimeWarning)
        return _plot(result, per_seed, out_dir)


def _plot(result: dict, per_seed: list, out_dir) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    out = pathlib.Path(out_dir)
    m = result["measured"]["actions"]
    paths = []
    colours = {"grasp": "tab:blue", "squash": "tab:red", "bend": "tab:green"}
    cfgs = result["config"]
    tag = f"{cfgs['backend']}, executor {cfgs['executor']}, {sum(m['trials_per_action'].values())} correct trials"
    if not m.get("rates"):
        return paths
    # bars with CIs per area
    fig, axs = plt.subplots(1, len(AREAS), figsize=(3.0 * len(AREAS), 3.4))
    for ax, a in zip(axs, AREAS):
        for k, act in enumerate(ACTIONS):
            r = m["rates"][a][act]
            ax.bar(k, r["mean"], color=colours[act], yerr=[[r["mean"] - r["ci_low"]], [r["ci_high"] - r["mean"]]],
                   capsize=3)
        ax.set_xticks(range(len(ACTIONS)))
        ax.set_xticklabels(ACTIONS, fontsize=8)
        ax.set_title(a, fontsize=9)
        ax.set_ylabel({"F1": "setpoint path (rad)"}.get(a, "rate (Hz/neuron)"), fontsize=7)
    fig.suptitle(f"Per-area activity during execution, mean and t95 CI ({tag})", fontsize=9)
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig_rates_bars.png", dpi=120))
    plt.close(fig)
    # differences with CIs
    fig, ax = plt.subplots(figsize=(8, 3.4))
    labels, k = [], 0
    for a in AREAS:
        if a == "F1":
            continue
        for j, (name, d) in enumerate(m["differences"][a].items()):
            ax.errorbar(k, d["diff"], yerr=[[d["diff"] - d["ci_low"]], [d["ci_high"] - d["diff"]]], fmt="o",
                        color=("tab:red", "tab:green", "tab:purple")[j], capsize=3)
            labels.append(f"{a}\n{name}")
            k += 1
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, fontsize=6)
    ax.set_ylabel("difference of rates (Hz/neuron)")
    ax.set_title(f"Differences between actions, Welch 95% CI ({tag})", fontsize=9)
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig_differences.png", dpi=120))
    plt.close(fig)
    # decoding
    dec = m["decoding"]
    names = list(dec)
    fig, ax = plt.subplots(figsize=(8, 3.4))
    for j, kind in enumerate(("pattern", "population_mean")):
        for k, a in enumerate(names):
            d = dec[a].get(kind)
            if d is None:
                continue
            ax.bar(k + (j - 0.5) * 0.38, d["accuracy"], 0.36, color=("tab:blue", "tab:orange")[j],
                   yerr=[[max(0, d["accuracy"] - d["wilson_low"])], [max(0, d["wilson_high"] - d["accuracy"])]],
                   capsize=3, label=("per-neuron pattern", "population mean only")[j] if k == 0 else None)
    ax.axhline(1 / 3, color="k", ls="--", lw=1, label="chance")
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("cross-validated accuracy")
    ax.set_title(f"Decoding the action (nearest centroid, {cfgs['folds']}-fold x {cfgs['repeats']}; Wilson 95%) ({tag})",
                 fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig_decoding.png", dpi=120))
    plt.close(fig)
    # time courses
    feats = [f for r in per_seed for f in r["features"]]
    fig, axs = plt.subplots(len(RECOGNITION) + 1, 2, figsize=(10, 8.5), sharex="col")
    for row, a in enumerate(RECOGNITION):
        for col, (key, grid, xl) in enumerate((("onset_tc", ONSET_GRID, "s after movement onset"),
                                               ("event_tc", EVENT_GRID, "s from the event (grasp / squash / bend)"))):
            ax = axs[row, col]
            for act in ACTIONS:
                x = np.array([f[key][a] for f in feats if f["action"] == act])
                if not len(x):
                    continue
                mu = np.nanmean(x, axis=0)
                n = np.sum(np.isfinite(x), axis=0)
                se = np.nanstd(x, axis=0, ddof=1) / np.sqrt(np.maximum(n, 1)) if len(x) > 1 else np.zeros_like(mu)
                ax.plot(grid, mu, color=colours[act], lw=1, label=f"{act} (n={len(x)})")
                ax.fill_between(grid, mu - 1.96 * se, mu + 1.96 * se, color=colours[act], alpha=0.2, lw=0)
            ax.axvline(0, color="k", lw=0.6)
            ax.set_ylabel(f"{a} (Hz/neuron)", fontsize=8)
            if row == 0:
                ax.set_title(("aligned to movement onset" if col == 0 else "aligned to the event's onset"), fontsize=9)
                ax.legend(fontsize=6)
            if row == len(RECOGNITION) - 1:
                pass
            axs[-1, col].set_xlabel(xl)
    for act in ACTIONS:
        x = np.array([f["f1_tc"] for f in feats if f["action"] == act])
        if len(x):
            axs[-1, 0].plot(ONSET_GRID, np.nanmean(x[:, :, 1], axis=0), color=colours[act], lw=1, label=f"{act}: elbow")
            axs[-1, 0].plot(ONSET_GRID, np.nanmean(x[:, :, 0], axis=0), color=colours[act], lw=1, ls="--")
    axs[-1, 0].set_ylabel("F1 setpoint (rad)\n-- shoulder, - elbow", fontsize=8)
    axs[-1, 1].axis("off")
    fig.suptitle(f"Population time courses, mean and 95% CI ({tag})", fontsize=9)
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig_timecourses.png", dpi=120))
    plt.close(fig)
    # perturbation
    rows = [t for r in per_seed for t in r["perturbation"]["trials"]]
    p = result["measured"].get("perturbation", {})
    if rows and p:
        fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
        cc = {"control": "tab:gray", "no_update": "tab:red", "online_update": "tab:green"}
        for t in rows:
            for cond, c in t["conditions"].items():
                if c.get("silent"):
                    continue
                axs[0].plot(c["t"], 100 * np.asarray(c["hand_to_B_m"]), color=cc[cond], lw=0.7, alpha=0.6)
                if c["goal_to_B_m"]:
                    axs[1].step(c["v1_t"], 100 * np.asarray(c["goal_to_B_m"]), where="post", color=cc[cond], lw=0.7,
                                alpha=0.6)
        for cond in cc:
            axs[0].plot([], [], color=cc[cond], label=cond.replace("_", " "))
        axs[0].set_xlabel("s after movement onset (object displaced at 0)")
        axs[0].set_ylabel("hand to the object's new place (cm)")
        axs[0].legend(fontsize=7)
        axs[0].set_title("hand path", fontsize=9)
        axs[1].set_xlabel("s after movement onset")
        axs[1].set_ylabel("F2/F4 goal (as a hand position) to new place (cm)")
        axs[1].set_title("F2/F4 goal held by F1 (V1 re-perceives every %.0f ms)" % (1000 * cfgs["sample_s"]), fontsize=9)
        conds = list(p)
        for k, cond in enumerate(conds):
            d = p[cond]
            # clipped at 0: at a rate of 0 or 1 the Wilson bound equals it up to rounding
            err = [[max(0.0, d["rate"] - d["wilson_low"])], [max(0.0, d["wilson_high"] - d["rate"])]]
            axs[2].bar(k, d["rate"], color=cc[cond], yerr=err, capsize=3)
        axs[2].set_xticks(range(len(conds)))
        axs[2].set_xticklabels([c.replace("_", " ") for c in conds], fontsize=8)
        axs[2].set_ylim(0, 1.05)
        axs[2].set_ylabel("touch success (Wilson 95%)")
        axs[2].set_title(f"object displaced {100 * cfgs['displacement_m']:.0f} cm at onset (Tunik 2005)", fontsize=9)
        fig.tight_layout()
        paths.append(atomic_savefig(fig, out / "fig_perturbation.png", dpi=120))
        plt.close(fig)
    return paths


def example_probes(out_dir, seed: int, agent, rec, gate, spiking: bool, learner=None) -> dict:
    """One probed episode per action (`neurocausal.probe.probe_episode`): every recorded
    area (V1, F2/F4, F2/F4-inh, STS, PF, F5m; F1 and VTA signals) aligned to the episode's
    phases and LF nodes, saved as ``probe_<action>.npz`` with a raster and the recognition
    pathway's pools (``probe_<action>_raster.png``, ``probe_<action>_recognition.png``)."""
    from neurocausal import probe as P

    out = pathlib.Path(out_dir)
    wseeds = SeedTree(seed).child("prediction_probes")
    written = {}
    worlds = {}
    for action in ACTIONS:
        for j in range(10):
            tr = _one_trial(action, j, j, worlds, wseeds, agent, rec, gate, spiking, learner)
            if tr.effect and tr.verb == action:
                break
        pr = P.probe_episode(tr.episode, result=tr.recognition, agent=agent if tr.f2f4 is not None else None,
                             f2f4_record=tr.f2f4, setpoint=tr.setpoint)
        pr.save_npz(out / f"probe_{action}.npz")
        P.plot_recognition(pr, out / f"probe_{action}_recognition.png")
        if pr.spikes:
            P.plot_raster(pr, out / f"probe_{action}_raster.png", t_range=(float(pr.bins[0]), float(pr.bins[-1])))
        written[action] = {"sentence": pr.meta["sentence"], "areas": list(pr.areas), "effect": bool(tr.effect),
                           "files": sorted(p.name for p in out.glob(f"probe_{action}*"))}
    return written


def warmup(backend: str, codegen: str):
    """Compile the spiking F2/F4 map and the recognition network once before workers fork."""
    if backend != "spiking":
        return
    from neurocausal.circuits.recognition import ActionRecognition

    rec = ActionRecognition(X.OBJECTS, backend="spiking", seeds=SeedTree(0), codegen=codegen)
    rec.observe([{"time": 0.1, "object": "tube", "kind": "touch", "value": 1.0, "retina": (0.0, 0.0)}],
                attend_at=(0.0, 0.0), t_end=0.3)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import reach_to_touch as rt

    rt.warmup(backend, codegen)


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, default_seeds=4)
    X.add_agent_option(ap, "who acts: the scripted executor, the trained causative agent, or auto")
    args = ap.parse_args(argv)
    _common.check_args(args)
    executor = X.resolve_executor(args.agent)
    if not X.recognition_available():
        raise ParameterError("neurocausal.circuits.recognition", None, "the recognition pathway (circuits/recognition.py)")
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    cfg = _config(args.quick)
    t0 = time.perf_counter()
    source = X.source_state()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = dict(quick=args.quick, backend=args.backend, codegen=args.codegen, executor=executor,
              probes_for=seeds[0], probes_dir=str(out.resolve()))   # the first seed also writes the example probes
    if args.jobs <= 1 or len(seeds) == 1:
        warmup(args.backend, args.codegen)
        per_seed = [_run_with_probes(s, **kw) for s in seeds]
    else:
        per_seed = _common.run_seeds(_run_with_probes, seeds, args.jobs,
                                     warmup=lambda: warmup(args.backend, args.codegen), quick=args.quick,
                                     backend=args.backend, codegen=args.codegen, executor=executor,
                                     probes_for=seeds[0], probes_dir=str(out.resolve()))
    feats = [f for r in per_seed for f in r["features"]]
    measured = {"actions": analyse(feats, cfg, seeds[0]), "perturbation": summarise_perturbation(per_seed)}
    attempts = {a: sum(1 for r in per_seed for s in r["trials"] if s["action"] == a) for a in ACTIONS}
    measured["actions"]["attempts_per_action"] = attempts
    config = {"backend": args.backend, "codegen": args.codegen if args.backend == "spiking" else None,
              "quick": args.quick, "executor": executor, "jobs": args.jobs, **cfg}
    elapsed = time.perf_counter() - t0
    slim = [{k: v for k, v in r.items() if k != "features"} | {"features": [_jsonable_features(f) for f in r["features"]]}
            for r in per_seed]
    save_features(per_seed, out / "predictions_trials.npz")
    result = {"measured": measured, "config": config}
    # the result first: a failing figure must not lose a measured run
    path = _common.write_result(out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=slim, elapsed_s=elapsed, extra={"probes": per_seed[0]["probes"], "source": source})
    plot(result, per_seed, out)
    m = measured["actions"]
    rows = []
    if m.get("rates"):
        for a in AREAS:
            r = m["rates"][a]
            rates = ", ".join(f"{act} {r[act]['mean']:.2f} [{r[act]['ci_low']:.2f}, {r[act]['ci_high']:.2f}]"
                              for act in ACTIONS)
            dd = m["differences"][a]
            diffs = ", ".join(f"{k} {d['diff']:+.2f} [{d['ci_low']:+.2f}, {d['ci_high']:+.2f}]" for k, d in dd.items())
            dec = m["decoding"][a]
            rows.append((f"{a}: rate per action", "STS/PF differ (§7.4)" if a in ("STS", "PF") else "-", rates))
            rows.append((f"{a}: differences (Welch 95%)", "", diffs))
            rows.append((f"{a}: decoding (pattern / mean)", "chance 33%",
                         f"{100 * dec['pattern']['accuracy']:.0f}% [{100 * dec['pattern']['wilson_low']:.0f}, "
                         f"{100 * dec['pattern']['wilson_high']:.0f}] / {100 * dec['population_mean']['accuracy']:.0f}% "
                         f"[{100 * dec['population_mean']['wilson_low']:.0f}, {100 * dec['population_mean']['wilson_high']:.0f}]"))
        pc = m["decoding"]["placement (control)"]["pattern"]
        rows.append(("placement alone (control): decoding", "chance 33%", f"{100 * pc['accuracy']:.0f}%"))
    rows.append(("correct trials / attempts per action", ">= 30",
                 ", ".join(f"{a} {m['trials_per_action'][a]}/{attempts[a]}" for a in ACTIONS)))
    for cond, d in measured["perturbation"].items():
        tt = d["time_to_touch_s"]
        rows.append((f"perturbed reach: {cond.replace('_', ' ')}", "aIPS corrects online" if cond == "online_update" else "",
                     f"{100 * d['rate']:.0f}% touched ({d['touched']}/{d['trials']}, Wilson [{100 * d['wilson_low']:.0f}, "
                     f"{100 * d['wilson_high']:.0f}]); t {tt['mean']:.2f} s" if tt else
                     f"{100 * d['rate']:.0f}% touched ({d['touched']}/{d['trials']})"))
    _common.print_table(rows, f"Neural predictions ({args.backend}, executor {executor}, {len(seeds)} seeds, "
                              f"{elapsed:.0f} s) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
