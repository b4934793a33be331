"""The sections of an agent file, written and restored by walking each class's declared state.

`neurocausal.agentfile` owns the file (format, checksum, atomic write); this module reads
the configuration back into parameter dataclasses, and fills and reads the file's three
sections from the ``_state`` declarations (`neurocausal.state`):

stage 1, `neurocausal.agent.Agent`
    Its declared attributes, under the names format 1 gave them: the brain's arrays
    (``f2f4.weights``, ``vta.v``, ``f5.maps.<i>``, ``f5.parallel``), the replay window
    (``memory.*``), the repertoire (``reaches.*``), ``rng_state``, ``counters``,
    ``spiking_runs`` (each realisation's run count), ``stages`` and ``history``.
stage 2, `neurocausal.grasp.GraspLearner` (the ``grasp`` section)
    Its parts' arrays as ``grasp.<path>`` (``grasp.critic.v``), its own arrays as
    ``grasp.state.<name>`` (listed in ``array_state``), ``rng`` as ``rng_state``, other
    generators in ``generators``, numbers and records in ``state``.
stage 3, `neurocausal.causative.CausativeLearner` (the ``causative`` section)
    Every declared array as ``causative.<path>``, generators and numbers by path in
    ``generators`` and ``counters``, its ``log`` and ``history`` in ``state``.

Restoring checks everything before writing anything: a saved value with no declared place,
a declared value missing from the file, a shape, a dtype, a non-finite value or a generator
state that does not fit raises `FileFormatError` naming the file and the entry.
"""
from __future__ import annotations

import dataclasses
import json
import re

import numpy as np

from . import state
from .errors import FileFormatError, ParameterError
from .state import ARRAY, GENERATOR, NONE, NUMBER, RECORD, StateError

# Agent's declared attributes that format 1 has a place for (`agent_payload`)
AGENT_LAYOUT = ("brain", "rng", "touch_events", "attempts", "physics_errors", "memory", "reaches", "history", "stages",
                "world_config")
COUNTERS = ("attempts", "touch_events", "physics_errors")
_RUNS = re.compile(r"realisation\.([^.]+)\.n_runs")
_F5 = re.compile(r"(f5\.(?:maps\.\d+|parallel))\.weights")


# -- JSON -------------------------------------------------------------------------------------
def to_jsonable(obj):
    """Parameter dataclasses, arrays and numpy scalars as JSON values."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj


def jsonable_or_none(value):
    """``value`` as JSON if it survives a round trip unchanged in kind, else None."""
    try:
        text = json.dumps(to_jsonable(value), allow_nan=True)
    except (TypeError, ValueError):
        return None
    return json.loads(text)


# -- configuration ----------------------------------------------------------------------------
def from_dict(cls, data, where: str):
    """Rebuild a frozen parameter dataclass from its JSON dict. The field's default tells
    what it holds (annotations are strings under ``from __future__ import annotations``):
    a nested dataclass is rebuilt recursively, a tuple default turns lists back to tuples.
    Fields missing from the file take their defaults; unknown fields are refused, except
    the class's ``_retired_fields``, which are dropped."""
    if not isinstance(data, dict):
        raise FileFormatError(f"{where}: expected an object, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    # fields an older version had and this one retired (given world facts, issue 17): dropped
    data = {k: v for k, v in data.items() if k not in getattr(cls, "_retired_fields", ())}
    # fields this version added, with the value a file written before them had
    data = {**{k: v for k, v in getattr(cls, "_absent_fields", {}).items() if k not in data}, **data}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise FileFormatError(f"{where}: fields {unknown} unknown to {cls.__name__} in this version of neurocausal")
    kwargs = {}
    for name, value in data.items():
        f = fields[name]
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = None
        if dataclasses.is_dataclass(default):
            value = from_dict(type(default), value, f"{where}.{name}")
        elif isinstance(default, tuple) and isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (ParameterError, TypeError, ValueError) as err:
        raise FileFormatError(f"{where}: invalid parameters ({err})") from None


def agent_configs(meta: dict, path) -> dict:
    """The stage-1 configuration of a file: seed, joint limits, the parameter dataclasses."""
    from neurocausal.agent import ExplorationParams, TouchTraining
    from neurocausal.circuits.brain import BrainConfig

    try:
        out = {
            "seed": int(meta["seed"]),
            "joint_limits": np.asarray(meta["joint_limits"], dtype=float),
            "brain_config": from_dict(BrainConfig, meta["brain_config"], f"{path}: brain_config"),
            "exploration": from_dict(ExplorationParams, meta["exploration"], f"{path}: exploration"),
            "training": from_dict(TouchTraining, meta["training"], f"{path}: training"),
            "f5_params": None,
        }
        if meta.get("f5_params") is not None:
            from neurocausal.circuits.premotor import PerturbationMapParams

            out["f5_params"] = from_dict(PerturbationMapParams, meta["f5_params"], f"{path}: f5_params")
    except KeyError as err:
        raise FileFormatError(f"{path}: metadata lacks {err}") from None
    except (TypeError, ValueError) as err:
        if isinstance(err, FileFormatError):
            raise
        raise FileFormatError(f"{path}: bad metadata ({err})") from None
    if out["joint_limits"].shape != (2, 2):
        raise FileFormatError(f"{path}: joint_limits has shape {out['joint_limits'].shape}, expected (2, 2)")
    return out


def check_generator_state(st, path, what: str) -> None:
    """Refuse a ``bit_generator.state`` that numpy cannot set."""
    try:
        np.random.default_rng(0).bit_generator.state = st
    except (KeyError, TypeError, ValueError) as err:
        raise FileFormatError(f"{path}: bad {what} ({err})") from None


def _check_float_array(path, name: str, a, shape, hint: str = "the configuration implies") -> None:
    if a is None:
        raise FileFormatError(f"{path}: array {name!r} is missing")
    if tuple(a.shape) != tuple(shape):
        raise FileFormatError(f"{path}: array {name!r} has shape {tuple(a.shape)}, {hint} {tuple(shape)}")
    if a.dtype.kind != "f":
        raise FileFormatError(f"{path}: array {name!r} has dtype {a.dtype}, expected float")


# -- stage 1: Agent ---------------------------------------------------------------------------
def _world_config(d, path):
    """A saved world record, checked (a file written before worlds were recorded has none:
    the default world)."""
    if d is None:
        return None
    from neurocausal.worlds.worldfile import world_from_dict, world_to_dict

    try:
        return world_to_dict(world_from_dict(d, where="world_config"))
    except ParameterError as err:
        raise FileFormatError(f"{path}: its world record is not a world ({err})") from None

def _check_layout(agent) -> None:
    extra = [n for n in state.declared(agent) if n not in AGENT_LAYOUT]
    if extra:
        raise StateError(f"Agent declares {extra} in _state; agent file format 2 has no place for them "
                         "(give them one in neurocausal.agentstate)")


def brain_name(path: str) -> str:
    """The format-1 name of a brain array: ``f2f4.map.weights`` -> ``f2f4.weights``,
    ``f5.maps.0.weights`` -> ``f5.maps.0``, ``f5.parallel.weights`` -> ``f5.parallel``."""
    if path == "f2f4.map.weights":
        return "f2f4.weights"
    m = _F5.fullmatch(path)
    return m.group(1) if m else path


def _brain_arrays(brain) -> dict:
    """file name -> (path, entry) of every declared array of the brain."""
    return {brain_name(p): e for p, e in state.walk(brain).entries.items() if e.kind == ARRAY}


def agent_payload(agent, history, stages) -> tuple[dict, dict]:
    """Stage 1's metadata (from ``rng_state`` on) and arrays, in format 1's order."""
    _check_layout(agent)
    walked = state.walk(agent.brain).entries
    arrays = {brain_name(p): np.asarray(e.value, dtype=np.float64) for p, e in walked.items() if e.kind == ARRAY}
    f5 = {k: arrays.pop(k) for k in list(arrays) if k.startswith("f5.")}     # format 1 wrote stage 2's F5 last
    mem = list(agent.memory)
    n_pre, n_post = agent.brain.f2f4.weights.shape[1], agent.brain.f2f4.weights.shape[0]
    arrays["memory.pre"] = np.array([e.pre for e in mem], dtype=np.float64).reshape(len(mem), -1) if mem else np.zeros((0, n_pre))
    arrays["memory.post"] = np.array([e.post for e in mem], dtype=np.float64).reshape(len(mem), -1) if mem else np.zeros((0, n_post))
    arrays["memory.score"] = np.array([e.score for e in mem], dtype=np.float64)
    arrays["memory.q"] = np.array([e.info.get("q", (np.nan, np.nan)) for e in mem], dtype=np.float64).reshape(-1, 2)
    arrays["memory.centroid"] = np.array([e.info.get("centroid", (np.nan, np.nan)) for e in mem],
                                         dtype=np.float64).reshape(-1, 2)
    # the motor repertoire that silent-map babbling starts from (every learned touch)
    arrays["reaches.centroid"] = np.array([c for c, _ in agent.reaches], dtype=np.float64).reshape(-1, 2)
    arrays["reaches.q"] = np.array([q for _, q in agent.reaches], dtype=np.float64).reshape(-1, 2)
    arrays.update(f5)
    if history is None:
        history = agent.history
    if stages is None:
        stages = agent.stages or (["touch"] if agent.attempts else [])
    meta = {
        "rng_state": agent.rng.bit_generator.state,
        "counters": {k: int(getattr(agent, k)) for k in COUNTERS},
        "memory": {"capacity": int(agent.memory.capacity), "n_added": int(agent.memory.n_added),
                   "contexts": [to_jsonable(e.context) for e in mem]},
        # The k-th spiking run draws brian2.seed from (seed, k): keep k so a loaded spiking
        # agent continues the same spike stream.
        "spiking_runs": {m.group(1): int(e.value) for p, e in walked.items()
                         if e.kind == NUMBER and (m := _RUNS.fullmatch(p))},
        "stages": list(stages),
        "history": to_jsonable(history),
        # the world it was trained in (the world file's dict; None: the default world)
        "world_config": to_jsonable(getattr(agent, "world_config", None)),
    }
    return meta, arrays


def check_agent(agent, meta: dict, arrays: dict, path) -> None:
    """Every array has the shape the configuration implies (the declared arrays of a fresh
    brain, the replay window, the repertoire), and is finite; counters and generator fit."""
    brain = agent.brain
    n_mem, n_reach = len(arrays.get("memory.score", ())), len(arrays.get("reaches.q", ()))
    n_post, n_pre = brain.f2f4.weights.shape
    # an optional entry a file predates (the body schema of files before 2026-12-17) stays fresh
    expected = {name: e.value.shape for name, e in _brain_arrays(brain).items()
                if not (e.optional and name not in arrays)}
    expected.update({"memory.pre": (n_mem, n_pre), "memory.post": (n_mem, n_post), "memory.score": (n_mem,),
                     "memory.q": (n_mem, 2), "memory.centroid": (n_mem, 2), "reaches.centroid": (n_reach, 2),
                     "reaches.q": (n_reach, 2)})
    for name, shape in expected.items():
        _check_float_array(path, name, arrays.get(name), shape)
    for name in expected:
        if name not in ("memory.q", "memory.centroid") and not np.all(np.isfinite(arrays[name])):
            raise FileFormatError(f"{path}: array {name!r} holds non-finite values")
    if n_mem > agent.memory.capacity:
        raise FileFormatError(f"{path}: {n_mem} replay experiences exceed the window of {agent.memory.capacity}")
    c = meta.get("counters", {})
    for key in COUNTERS:
        v = c.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise FileFormatError(f"{path}: counter {key!r} is {v!r}, expected a non-negative integer")
    check_generator_state(meta.get("rng_state"), path, "exploration generator state")


def apply_agent(agent, meta: dict, arrays: dict, path) -> None:
    """Write the saved stage-1 state into ``agent`` (all checks first: nothing is written
    unless everything is valid)."""
    from neurocausal.replay import Experience

    check_agent(agent, meta, arrays, path)
    walked = state.walk(agent.brain).entries
    runs = meta.get("spiking_runs") or {}
    for p, e in walked.items():
        m = _RUNS.fullmatch(p)
        if e.kind == ARRAY:
            if brain_name(p) in arrays:      # (check_agent: only optional entries may be absent)
                e.value[...] = arrays[brain_name(p)]
        elif e.kind == NUMBER and m and m.group(1) in runs:
            e.put(int(runs[m.group(1)]))
    agent.rng.bit_generator.state = meta["rng_state"]
    for key in COUNTERS:
        setattr(agent, key, meta["counters"][key])
    agent.memory.clear()
    contexts = meta.get("memory", {}).get("contexts") or [None] * len(arrays["memory.score"])
    for i in range(len(arrays["memory.score"])):
        agent.memory.add(Experience(arrays["memory.pre"][i].copy(), arrays["memory.post"][i].copy(),
                                    float(arrays["memory.score"][i]), context=contexts[i],
                                    info={"q": arrays["memory.q"][i].copy(), "centroid": arrays["memory.centroid"][i].copy()}))
    agent.memory.n_added = int(meta.get("memory", {}).get("n_added", len(agent.memory)))
    agent.reaches = [(c.copy(), q.copy()) for c, q in zip(arrays["reaches.centroid"], arrays["reaches.q"])]
    agent.history = meta.get("history")
    agent.stages = list(meta.get("stages") or [])
    agent.world_config = _world_config(meta.get("world_config"), path)


# -- stage 2: GraspLearner --------------------------------------------------------------------
def grasp_payload(learner) -> tuple[dict, dict]:
    """The ``grasp`` section and arrays of a stage-2 learner, from its declared state."""
    walked = state.walk(learner).entries
    parts, own, generators, kept, skipped = {}, {}, {}, {}, []
    for p, e in walked.items():
        if "." in p:
            if e.kind in (NUMBER, GENERATOR):
                raise StateError(f"GraspLearner.{p}: format 2 keeps the arrays of a stage-2 learner's parts, "
                                 f"not a {e.kind}; declare it on the learner itself")
            if e.kind == ARRAY:
                parts[p] = e.value
        elif e.kind == ARRAY:
            own[p] = e.value
        elif e.kind == GENERATOR:
            if p != "rng":
                generators[p] = e.value.bit_generator.state
        else:
            j = jsonable_or_none(e.value)
            if j is None and e.value is not None:
                skipped.append(p)
            else:
                kept[p] = j
    arrays = {f"grasp.{p}": np.asarray(v, dtype=np.float64) for p, v in parts.items()}
    arrays.update({f"grasp.state.{p}": np.asarray(own[p]) for p in sorted(own)})
    f1 = getattr(learner.agent.brain, "f1", None)
    removal = getattr(getattr(f1, "params", None), "removal_distance", None)
    section = {
        "params": to_jsonable(learner.params),
        "critic_params": to_jsonable(learner.critic.params),
        "removal_distance": None if removal is None else float(removal),
        "rng_state": learner.rng.bit_generator.state,
        "generators": dict(sorted(generators.items())),
        "state": dict(sorted(kept.items())),
        "array_state": sorted(own),
        "skipped": sorted(skipped),
    }
    return section, arrays


def grasp_configs(meta: dict, path) -> dict:
    """The stage-2 parameters of a file (``GraspParams``, the critic's ``VTAParams``, F1's
    removal distance), its generator states checked."""
    from neurocausal.circuits.dopamine import VTAParams
    from neurocausal.grasp import GraspParams

    g = meta["grasp"]
    try:
        out = {"params": from_dict(GraspParams, g["params"], f"{path}: grasp.params"),
               "critic_params": from_dict(VTAParams, g["critic_params"], f"{path}: grasp.critic_params"),
               "removal_distance": g.get("removal_distance")}
        rng_state = g["rng_state"]
    except KeyError as err:
        raise FileFormatError(f"{path}: the grasp section lacks {err}") from None
    rd = out["removal_distance"]
    if rd is not None and (isinstance(rd, bool) or not isinstance(rd, (int, float)) or not np.isfinite(rd) or rd <= 0):
        raise FileFormatError(f"{path}: grasp.removal_distance is {rd!r}, expected a positive number (m)")
    check_generator_state(rng_state, path, "grasp exploration generator state")
    for name, st in (g.get("generators") or {}).items():
        check_generator_state(st, path, f"generator state of grasp.{name}")
    return out


def check_grasp(learner, meta: dict, arrays: dict, path) -> tuple[dict, list, dict]:
    """Check the ``grasp`` section against the learner's declarations (and every declared
    entry against the file); returns the saved state, own arrays and generators to write."""
    g = meta["grasp"]
    walked = state.walk(learner).entries
    names, opt = state.declared(learner), state.optional(learner)
    for p, e in walked.items():
        if "." in p and e.kind == ARRAY:
            key = f"grasp.{p}"
            a = arrays.get(key)
            if a is None:
                raise FileFormatError(f"{path}: array {key!r} is missing")
            if a.shape != e.value.shape or a.dtype.kind != "f" or not np.all(np.isfinite(a)):
                raise FileFormatError(f"{path}: array {key!r} has shape {a.shape} / non-finite values; the F5 goal "
                                      f"code implies {e.value.shape}")
    kept = g.get("state") or {}
    if not isinstance(kept, dict):
        raise FileFormatError(f"{path}: grasp.state is not an object")
    gone = state.retired(learner)
    kept = {k: v for k, v in kept.items() if k not in gone}
    own = [n for n in (g.get("array_state") or []) if n not in gone]
    gens = g.get("generators") or {}
    for name in [*kept, *own, *gens]:
        if name not in names or name in ("critic", "rng"):
            raise FileFormatError(f"{path}: saved grasp state {name!r} has no place in this GraspLearner "
                                  f"(it declares {list(names)})")
    for name in own:
        if f"grasp.state.{name}" not in arrays:
            raise FileFormatError(f"{path}: array 'grasp.state.{name}' is missing")
    for name in gens:
        if walked.get(name) is None or walked[name].kind != GENERATOR:
            raise FileFormatError(f"{path}: saved generator grasp.{name} has no generator to go to")
    for name in names:
        if name not in opt and name not in ("critic", "rng") and name not in kept and name not in own \
                and name not in gens:
            raise FileFormatError(f"{path}: the grasp section lacks {name!r}, which GraspLearner declares")
    return kept, own, gens


def apply_grasp(learner, meta: dict, arrays: dict, cfg: dict, path) -> None:
    """Write the saved stage-2 state into a freshly built learner (checks first)."""
    from neurocausal.circuits.dopamine import VTA

    g = meta["grasp"]
    kept, own, gens = check_grasp(learner, meta, arrays, path)
    # everything checked: write
    if learner.critic.params != cfg["critic_params"]:
        learner.critic = VTA(len(learner.critic.v), cfg["critic_params"])
    for p, e in state.walk(learner).entries.items():
        if "." in p and e.kind == ARRAY:
            e.value[...] = arrays[f"grasp.{p}"]
    learner.rng.bit_generator.state = g["rng_state"]
    for name, st in gens.items():
        getattr(learner, name).bit_generator.state = st
    for name, value in kept.items():
        setattr(learner, name, value)
    for name in own:
        setattr(learner, name, arrays[f"grasp.state.{name}"].copy())
    rd = cfg["removal_distance"]
    if rd is not None and hasattr(learner, "set_removal_distance"):
        f1p = getattr(getattr(learner.agent.brain, "f1", None), "params", None)
        if getattr(f1p, "removal_distance", None) != rd:
            learner.set_removal_distance(float(rd))


# -- stage 3: CausativeLearner ----------------------------------------------------------------
def causative_payload(cl) -> tuple[dict, dict]:
    """The ``causative`` section and arrays of a stage-3 learner, from its declared state."""
    arrays, generators, counters, kept = {}, {}, {}, {}
    for p, e in state.walk(cl).entries.items():
        if e.kind == ARRAY:
            arrays[f"causative.{p}"] = np.asarray(e.value)
        elif e.kind == GENERATOR:
            generators[p] = e.value.bit_generator.state
        elif e.kind == NUMBER:
            counters[p] = e.value.item() if hasattr(e.value, "item") else e.value
        elif e.kind == RECORD and "." not in p and isinstance(e.value, (list, dict)):
            j = jsonable_or_none(e.value)
            if j is not None:
                kept[p] = j
    section = {
        "params": to_jsonable(cl.params),
        "map_params": to_jsonable(getattr(cl.cmap, "params", None)),
        "recognition_params": to_jsonable(getattr(cl.recognition, "params", None)),
        "object_names": list(cl.object_names),
        "generators": generators,
        "counters": counters,
        "state": kept,
    }
    return section, arrays


def check_causative(cl, c: dict, arrays: dict, path) -> list:
    """Check every saved entry against the learner's declarations (and every declared one
    against the file); returns the writes ``(entry, value)`` to make."""
    walked = state.walk(cl)
    fresh = walked.entries
    writes, saved_paths = [], set()
    for key, saved in arrays.items():
        if not key.startswith("causative."):
            continue
        p = key[len("causative."):]
        saved_paths.add(p)
        e = fresh.get(p)
        if e is None and (walked.under_none(p) or walked.under_optional(p)):
            continue            # working state of the last attempt, or another realisation's
        if e is not None and e.kind == NONE:
            writes.append((e, saved.copy()))        # an attribute that is None until first use
            continue
        if e is None or e.kind != ARRAY or e.value.shape != saved.shape:
            raise FileFormatError(f"{path}: saved array {key!r} {saved.shape} has no matching place in this "
                                  f"CausativeLearner ({None if e is None else getattr(e.value, 'shape', type(e.value))})")
        if saved.dtype.kind == "f" and not np.all(np.isfinite(saved)):
            raise FileFormatError(f"{path}: array {key!r} holds non-finite values")
        writes.append((e, saved))
    for what, kind, items in (("generator", GENERATOR, c.get("generators") or {}),
                              ("counter", NUMBER, c.get("counters") or {})):
        for p, v in items.items():
            saved_paths.add(p)
            e = fresh.get(p)
            if e is None and walked.under_optional(p):
                continue
            if e is None or e.kind != kind or (kind == NUMBER and (isinstance(v, bool) or not isinstance(v, (int, float)))):
                raise FileFormatError(f"{path}: saved {what} {p!r} = {v!r} has no place in this CausativeLearner")
            if kind == GENERATOR:
                check_generator_state(v, path, f"generator state {p!r}")
            writes.append((e, v))
    missing = [p for p, e in fresh.items() if e.kind in (ARRAY, GENERATOR, NUMBER) and not e.optional
               and p not in saved_paths]
    if missing:
        raise FileFormatError(f"{path}: the causative section lacks {missing}, which this CausativeLearner declares")
    return writes


def apply_causative(cl, c: dict, arrays: dict, path) -> None:
    """Check every saved entry against the fresh learner, then write (nothing on a mismatch)."""
    writes = check_causative(cl, c, arrays, path)
    for e, v in writes:
        if e.kind == ARRAY:
            e.value[...] = v
        elif e.kind == GENERATOR:
            e.value.bit_generator.state = v
        elif e.kind == NUMBER:
            e.put(type(e.value)(v) if isinstance(e.value, (int, float)) else v)
        else:
            e.put(v)
    for name, v in (c.get("state") or {}).items():
        setattr(cl, name, v)
