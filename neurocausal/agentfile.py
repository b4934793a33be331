"""Saved agents: one ``.npz`` file that loads back to an agent behaving identically.

The file is a numpy ``.npz`` archive (a zip of ``.npy`` arrays, read with
``allow_pickle=False``, so loading a file never runs code from it):

``meta``
    UTF-8 JSON as a ``uint8`` array: ``format`` (``"neurocausal.agent"``),
    ``format_version``, the agent's ``seed`` and ``joint_limits``, its configuration (the
    frozen dataclasses ``brain_config``, ``exploration``, ``training`` as dicts), the
    exploration generator's ``bit_generator.state``, the counters (``attempts``,
    ``touch_events``, ``physics_errors``), the replay memory's capacity and count, the run
    count of each spiking map (its brian2 seed stream), the ``stages`` trained, the training
    ``history`` if there is one, ``versions()``, ``saved_at``, and the name, shape and dtype
    of every array below.
``f2f4.weights``
    The learned V1 -> F2/F4 matrix (thesis §4.2.3).
``vta.v``
    The critic's weights (the per-context expectation of the VTA, §4.1.2).
``memory.pre``, ``memory.post``, ``memory.score``, ``memory.q``, ``memory.centroid``, ``reaches.centroid``, ``reaches.q``
    The replay window (§4.1.1), oldest first.
``f5.maps.<i>``, ``f5.parallel``
    The F5 perturbation map of stage 2 when the brain has one (with ``f5_params`` in meta).
``grasp.critic.v``, ``grasp.state.<name>`` (format 2, a saved `GraspLearner` only)
    The grasp critic's weights (mPFC's expected grasp reward per F5 goal context, §4.3.4)
    and any array-valued attribute of the learner.
``checksum``
    SHA-256 (hex, as ``uint8``) over the name, dtype, shape and bytes of every other array.

Format 2 adds ``kind`` to ``meta`` (`KINDS`: ``"agent"``, ``"grasp_learner"``,
``"causative_learner"``) and, for a stage-2 learner (`neurocausal.grasp.GraspLearner`), a
``grasp`` section: its ``params`` (``GraspParams``), the critic's ``VTAParams``, F1's removal
distance, the exploration generator's state and its other attributes (counters, the training
``log``). A stage-3 learner (`neurocausal.causative.CausativeLearner`) adds a ``causative``
section (its ``CausativeParams``, causative-map and recognition parameters, object names,
generators, counters, log and history) and ``causative.<attribute path>`` arrays (the
causative map's weights, the mPFC critics, AIP, ...), found by walking its attributes and
written back into a freshly built learner; a saved path the new learner has no place for is
refused. Format-1 files (stage 1 only) are still read; they hold an agent.

A file that cannot be read, fails its checksum, has another format version, or holds arrays
whose shapes disagree with its configuration raises `FileFormatError`; the agent is built
and checked completely before it is returned, so a bad file never gives a half-loaded agent.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import pathlib
import time

import numpy as np

from .errors import FileFormatError, ParameterError
from .io import atomic_write_bytes
from .versions import versions

__all__ = ["FORMAT", "FORMAT_VERSION", "READABLE_VERSIONS", "KINDS", "save_agent", "load_agent", "load_learner",
           "load_causative", "load", "is_causative", "restore_causative",
           "read_agent_file", "restore_agent", "restore_learner", "agent_config", "file_kind", "is_learner"]

FORMAT = "neurocausal.agent"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
KINDS = ("agent", "grasp_learner", "causative_learner")
# attributes of a GraspLearner saved through their own entries, not as plain state
_LEARNER_OBJECTS = ("agent", "params", "f5", "critic", "rng")


# -- configuration <-> JSON -------------------------------------------------------------------
def _to_jsonable(obj):
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [_to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj


def _from_dict(cls, data, where: str):
    """Rebuild a frozen parameter dataclass from its JSON dict. The field's default tells
    what it holds (annotations are strings under ``from __future__ import annotations``):
    a nested dataclass is rebuilt recursively, a tuple default turns lists back to tuples.
    Fields missing from the file take their defaults; unknown fields are refused."""
    if not isinstance(data, dict):
        raise FileFormatError(f"{where}: expected an object, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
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
            value = _from_dict(type(default), value, f"{where}.{name}")
        elif isinstance(default, tuple) and isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (ParameterError, TypeError, ValueError) as err:
        raise FileFormatError(f"{where}: invalid parameters ({err})") from None


def agent_config(agent) -> dict:
    """What defines the agent before it learns anything: seed, joint limits and the parameter
    dataclasses, as a JSON-able dict (two agents with equal configs differ only in state)."""
    return {
        "seed": int(agent.seeds.seed),
        "joint_limits": np.asarray(agent.brain.joint_limits, dtype=float).tolist(),
        "brain_config": _to_jsonable(agent.brain.config),
        "exploration": _to_jsonable(agent.exploration),
        "training": _to_jsonable(agent.training),
        "f5_params": None if getattr(agent.brain, "f5", None) is None else _to_jsonable(agent.brain.f5.params),
    }


# -- arrays and checksum ----------------------------------------------------------------------
def _checksum(arrays: dict) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == "checksum":
            continue
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode("utf-8") + b"\0" + a.dtype.str.encode("ascii") + b"\0" + repr(a.shape).encode("ascii") + b"\0")
        h.update(a.tobytes())
    return h.hexdigest()


def _text_array(text: str) -> np.ndarray:
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8).copy()


def _f5_arrays(f5) -> dict:
    out = {f"f5.maps.{i}": m.weights for i, m in enumerate(f5.maps)}
    if getattr(f5, "parallel", None) is not None:
        out["f5.parallel"] = f5.parallel.weights
    return out


# -- save -------------------------------------------------------------------------------------
def is_learner(obj) -> bool:
    """Whether ``obj`` is a stage-2 learner (a `neurocausal.grasp.GraspLearner`: it wraps an
    agent and owns an F5 map and a grasp critic) rather than an `Agent`."""
    return all(hasattr(obj, k) for k in ("agent", "f5", "critic", "params"))


def _agent_payload(agent, history, stages) -> tuple[dict, dict]:
    brain = agent.brain
    arrays = {
        "f2f4.weights": np.asarray(brain.f2f4.weights, dtype=np.float64),
        "vta.v": np.asarray(brain.vta.v, dtype=np.float64),
    }
    mem = list(agent.memory)
    n_pre, n_post = brain.f2f4.weights.shape[1], brain.f2f4.weights.shape[0]
    arrays["memory.pre"] = np.array([e.pre for e in mem], dtype=np.float64).reshape(len(mem), -1) if mem else np.zeros((0, n_pre))
    arrays["memory.post"] = np.array([e.post for e in mem], dtype=np.float64).reshape(len(mem), -1) if mem else np.zeros((0, n_post))
    arrays["memory.score"] = np.array([e.score for e in mem], dtype=np.float64)
    arrays["memory.q"] = np.array([e.info.get("q", (np.nan, np.nan)) for e in mem], dtype=np.float64).reshape(-1, 2)
    arrays["memory.centroid"] = np.array([e.info.get("centroid", (np.nan, np.nan)) for e in mem], dtype=np.float64).reshape(-1, 2)
    # the motor repertoire that silent-map babbling starts from (every learned touch)
    reaches = getattr(agent, "reaches", [])
    arrays["reaches.centroid"] = np.array([c for c, _ in reaches], dtype=np.float64).reshape(-1, 2)
    arrays["reaches.q"] = np.array([q for _, q in reaches], dtype=np.float64).reshape(-1, 2)
    if getattr(brain, "f5", None) is not None:
        arrays.update({k: np.asarray(v, dtype=np.float64) for k, v in _f5_arrays(brain.f5).items()})
    if history is None:
        history = getattr(agent, "history", None)
    if stages is None:
        stages = getattr(agent, "stages", None) or (["touch"] if agent.attempts else [])
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "kind": "agent",
        **agent_config(agent),
        "rng_state": agent.rng.bit_generator.state,
        "counters": {"attempts": int(agent.attempts), "touch_events": int(agent.touch_events),
                     "physics_errors": int(agent.physics_errors)},
        "memory": {"capacity": int(agent.memory.capacity), "n_added": int(agent.memory.n_added),
                   "contexts": [_to_jsonable(e.context) for e in mem]},
        # The k-th spiking run draws brian2.seed from (seed, k): keep k so a loaded spiking
        # agent continues the same spike stream.
        "spiking_runs": {k: int(r.n_runs) for k, r in brain.realisation.items() if hasattr(r, "n_runs")},
        "stages": list(stages),
        "history": _to_jsonable(history),
    }
    return meta, arrays


def _jsonable_or_none(value):
    """``value`` as JSON if it survives a round trip unchanged in kind, else None."""
    try:
        text = json.dumps(_to_jsonable(value), allow_nan=True)
    except (TypeError, ValueError):
        return None
    return json.loads(text)


def _learner_payload(learner) -> tuple[dict, dict]:
    """The ``grasp`` section and arrays of a stage-2 learner: everything `GraspLearner`
    learns or counts. Beside the critic, the parameters and the generator, every other
    attribute is kept generically (arrays as arrays, JSON-able values in the metadata), so
    counters a later `GraspLearner` adds are saved too; what cannot be kept is listed in
    ``skipped``."""
    arrays = {"grasp.critic.v": np.asarray(learner.critic.v, dtype=np.float64)}
    state, generators, skipped, array_attrs = {}, {}, [], []
    for name, value in sorted(vars(learner).items()):
        if name in _LEARNER_OBJECTS or name.startswith("__"):
            continue
        if isinstance(value, np.random.Generator):
            generators[name] = value.bit_generator.state
        elif isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            arrays[f"grasp.state.{name}"] = np.asarray(value)
            array_attrs.append(name)
        else:
            j = _jsonable_or_none(value)
            if j is None and value is not None:
                skipped.append(name)
            else:
                state[name] = j
    f1 = getattr(learner.agent.brain, "f1", None)
    removal = getattr(getattr(f1, "params", None), "removal_distance", None)
    section = {
        "params": _to_jsonable(learner.params),
        "critic_params": _to_jsonable(learner.critic.params),
        "removal_distance": None if removal is None else float(removal),
        "rng_state": learner.rng.bit_generator.state,
        "generators": generators,
        "state": state,
        "array_state": array_attrs,
        "skipped": skipped,
    }
    return section, arrays


def save_agent(agent, path, *, history=None, stages=None, compress: bool = True) -> pathlib.Path:
    """Write an agent, or a stage-2 learner, to one ``.npz`` file, atomically (readers see the
    old file or the whole new one, never a partial write).

    Parameters
    ----------
    agent : neurocausal.agent.Agent or neurocausal.grasp.GraspLearner
        A learner is saved with its agent (``kind = "grasp_learner"``); `load_learner`
        rebuilds it, `load_agent` its agent.
    path : str or path-like
    history : dict, optional
        Training history to keep with the agent (JSON-able); default ``agent.history`` if the
        agent has one (a learner's agent keeps its touch history; the learner's own
        ``history`` of grasp attempts is saved with the learner's state).
    stages : sequence of str, optional
        Stages trained; default ``agent.stages`` if present, else ``["touch"]`` once it has
        made an attempt (a learner adds ``"grasp"``).
    compress : bool
        Deflate the arrays (default; the learned maps are sparse, about 10x smaller).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> save_agent(agent, "touch.npz")                      # doctest: +SKIP
    >>> agent = load_agent("touch.npz")                     # doctest: +SKIP
    """
    causative = agent if is_causative(agent) else None
    learner = causative.grasp if causative is not None else (agent if is_learner(agent) else None)
    if learner is not None:
        agent = learner.agent       # its own (touch) history; the learner's is in its state
        if stages is None:
            stages = list(getattr(agent, "stages", None) or (["touch"] if agent.touch_events else []))
            if "grasp" not in stages:
                stages.append("grasp")
    meta, arrays = _agent_payload(agent, history, stages)
    if learner is not None:
        if getattr(agent.brain, "f5", None) is not learner.f5:
            raise ParameterError("save_agent.agent", "a GraspLearner whose F5 is not its brain's",
                                 "a learner built with GraspLearner(agent, params)")
        meta["kind"] = "grasp_learner"
        meta["grasp"], extra = _learner_payload(learner)
        arrays.update(extra)
    if causative is not None:
        if "causative" not in meta["stages"]:
            meta["stages"] = list(meta["stages"]) + ["causative"]
        meta["kind"] = "causative_learner"
        meta["causative"], extra = _causative_payload(causative)
        arrays.update(extra)
    meta["versions"] = versions()
    meta["saved_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    meta["arrays"] = {k: {"shape": list(v.shape), "dtype": v.dtype.str} for k, v in arrays.items()}
    arrays["meta"] = _text_array(json.dumps(meta, allow_nan=True))
    arrays["checksum"] = _text_array(_checksum(arrays))
    buf = io.BytesIO()
    (np.savez_compressed if compress else np.savez)(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


# -- load -------------------------------------------------------------------------------------
def read_agent_file(path) -> tuple[dict, dict]:
    """Read and check a saved agent without building it.

    Returns
    -------
    meta : dict
    arrays : dict of name -> ndarray

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    FileFormatError
        Unreadable (corrupted, truncated, not an ``.npz``), checksum mismatch, another
        format or format version, or missing arrays.
    """
    import zipfile
    import zlib

    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such agent file")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as err:
        raise FileFormatError(f"{path}: not a readable neurocausal agent file (corrupted or truncated? {err})") from None
    for key in ("meta", "checksum"):
        if key not in arrays:
            raise FileFormatError(f"{path}: not a neurocausal agent file (no {key!r} entry)")
    try:
        stored = arrays["checksum"].tobytes().decode("ascii")
        meta = json.loads(arrays["meta"].tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FileFormatError(f"{path}: unreadable metadata ({err})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise FileFormatError(f"{path}: not a neurocausal agent file (format {meta.get('format') if isinstance(meta, dict) else None!r})")
    if meta.get("format_version") not in READABLE_VERSIONS or isinstance(meta.get("format_version"), bool):
        made_by = (meta.get("versions") or {}).get("neurocausal")
        raise FileFormatError(f"{path}: agent file format version {meta.get('format_version')!r} (written by neurocausal "
                              f"{made_by}); this neurocausal reads versions {', '.join(map(str, READABLE_VERSIONS))}")
    kind = meta.setdefault("kind", "agent")          # format 1: always an agent
    if kind not in KINDS or (kind != "agent" and not isinstance(meta.get("grasp"), dict)):
        raise FileFormatError(f"{path}: unknown kind of saved object {kind!r} (or its 'grasp' section is missing)")
    if _checksum(arrays) != stored:
        raise FileFormatError(f"{path}: checksum mismatch: the file is corrupted (or was edited)")
    missing = sorted(set(meta.get("arrays", {})) - set(arrays))
    if missing:
        raise FileFormatError(f"{path}: arrays {missing} listed in the metadata are missing")
    return meta, arrays


def _configs(meta: dict, path) -> dict:
    from neurocausal.agent import ExplorationParams, TouchTraining
    from neurocausal.circuits.brain import BrainConfig

    try:
        out = {
            "seed": int(meta["seed"]),
            "joint_limits": np.asarray(meta["joint_limits"], dtype=float),
            "brain_config": _from_dict(BrainConfig, meta["brain_config"], f"{path}: brain_config"),
            "exploration": _from_dict(ExplorationParams, meta["exploration"], f"{path}: exploration"),
            "training": _from_dict(TouchTraining, meta["training"], f"{path}: training"),
            "f5_params": None,
        }
        if meta.get("f5_params") is not None:
            from neurocausal.circuits.premotor import PerturbationMapParams

            out["f5_params"] = _from_dict(PerturbationMapParams, meta["f5_params"], f"{path}: f5_params")
    except KeyError as err:
        raise FileFormatError(f"{path}: metadata lacks {err}") from None
    except (TypeError, ValueError) as err:
        if isinstance(err, FileFormatError):
            raise
        raise FileFormatError(f"{path}: bad metadata ({err})") from None
    if out["joint_limits"].shape != (2, 2):
        raise FileFormatError(f"{path}: joint_limits has shape {out['joint_limits'].shape}, expected (2, 2)")
    return out


def _check_arrays(agent, meta: dict, arrays: dict, path) -> None:
    """Every array has the shape the configuration implies, and is finite."""
    brain = agent.brain
    n_mem = len(arrays.get("memory.score", ()))
    expected = {
        "f2f4.weights": brain.f2f4.weights.shape,
        "vta.v": brain.vta.v.shape,
        "memory.pre": (n_mem, brain.f2f4.weights.shape[1]),
        "memory.post": (n_mem, brain.f2f4.weights.shape[0]),
        "memory.score": (n_mem,),
        "memory.q": (n_mem, 2),
        "memory.centroid": (n_mem, 2),
        "reaches.centroid": (len(arrays.get("reaches.q", ())), 2),
        "reaches.q": (len(arrays.get("reaches.q", ())), 2),
    }
    if brain.f5 is not None:
        expected.update({k: v.shape for k, v in _f5_arrays(brain.f5).items()})
    for name, shape in expected.items():
        if name not in arrays:
            raise FileFormatError(f"{path}: array {name!r} is missing")
        a = arrays[name]
        if tuple(a.shape) != tuple(shape):
            raise FileFormatError(f"{path}: array {name!r} has shape {tuple(a.shape)}, the configuration implies {tuple(shape)}")
        if a.dtype.kind != "f":
            raise FileFormatError(f"{path}: array {name!r} has dtype {a.dtype}, expected float")
    for name in ("f2f4.weights", "vta.v", "memory.pre", "memory.post", "memory.score", "reaches.centroid", "reaches.q"):
        if not np.all(np.isfinite(arrays[name])):
            raise FileFormatError(f"{path}: array {name!r} holds non-finite values")
    if n_mem > agent.memory.capacity:
        raise FileFormatError(f"{path}: {n_mem} replay experiences exceed the window of {agent.memory.capacity}")
    c = meta.get("counters", {})
    for key in ("attempts", "touch_events", "physics_errors"):
        v = c.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise FileFormatError(f"{path}: counter {key!r} is {v!r}, expected a non-negative integer")
    try:
        probe = np.random.default_rng(0)
        probe.bit_generator.state = meta["rng_state"]
    except (KeyError, TypeError, ValueError) as err:
        raise FileFormatError(f"{path}: bad exploration generator state ({err})") from None


def _apply(agent, meta: dict, arrays: dict, path) -> None:
    """Write the saved state into ``agent`` (all checks first: nothing is written unless
    everything is valid)."""
    from neurocausal.replay import Experience

    _check_arrays(agent, meta, arrays, path)
    brain = agent.brain
    brain.f2f4.weights[...] = arrays["f2f4.weights"]
    brain.vta.v[...] = arrays["vta.v"]
    if brain.f5 is not None:
        for k, w in _f5_arrays(brain.f5).items():
            w[...] = arrays[k]
    agent.rng.bit_generator.state = meta["rng_state"]
    c = meta["counters"]
    agent.attempts, agent.touch_events, agent.physics_errors = c["attempts"], c["touch_events"], c["physics_errors"]
    agent.memory.clear()
    contexts = meta.get("memory", {}).get("contexts") or [None] * len(arrays["memory.score"])
    for i in range(len(arrays["memory.score"])):
        agent.memory.add(Experience(arrays["memory.pre"][i].copy(), arrays["memory.post"][i].copy(),
                                    float(arrays["memory.score"][i]), context=contexts[i],
                                    info={"q": arrays["memory.q"][i].copy(), "centroid": arrays["memory.centroid"][i].copy()}))
    agent.memory.n_added = int(meta.get("memory", {}).get("n_added", len(agent.memory)))
    agent.reaches = [(c.copy(), q.copy()) for c, q in zip(arrays["reaches.centroid"], arrays["reaches.q"])]
    for k, n in (meta.get("spiking_runs") or {}).items():
        r = brain.realisation.get(k)
        if r is not None and hasattr(r, "n_runs"):
            r.n_runs = int(n)
    agent.history = meta.get("history")
    agent.stages = list(meta.get("stages") or [])


def load_agent(path, *, backend: str | None = None, codegen: str | None = None):
    """Rebuild a saved agent.

    Parameters
    ----------
    path : str or path-like
    backend : "spiking" | "rate", optional
        Run the loaded agent on another realisation (the weights are shared, so what was
        learned carries over); default the one it was saved with. Only the saved one
        reproduces the saved agent's next attempts bit for bit.
    codegen : "cython" | "numpy", optional

    Returns
    -------
    neurocausal.agent.Agent
        With ``history`` (the saved training history or None) and ``stages`` set. From a
        stage-2 file, the learner's agent (with its F5 map); `load_learner` gives the
        learner.

    Raises
    ------
    FileNotFoundError, FileFormatError
    """
    meta, arrays = read_agent_file(path)
    return _build_agent(meta, arrays, path, backend, codegen)


def _build_agent(meta, arrays, path, backend, codegen):
    from neurocausal.agent import Agent

    cfg = _configs(meta, path)
    bc = cfg["brain_config"]
    try:
        agent = Agent(cfg["joint_limits"], seed=cfg["seed"], backend=backend or bc.backend,
                      codegen=codegen or bc.codegen, brain_config=bc, exploration=cfg["exploration"],
                      training=cfg["training"])
    except ParameterError as err:
        if backend is not None or codegen is not None:
            raise
        raise FileFormatError(f"{path}: the saved configuration does not build an agent ({err})") from None
    if cfg["f5_params"] is not None:
        agent.brain.add_f5(cfg["f5_params"])
    _apply(agent, meta, arrays, path)
    return agent


def _check_agent_config(agent, meta: dict, path, hint: str = "") -> None:
    """Refuse a file saved from an agent of another configuration (`agent_config`: seed,
    joint limits, parameter dataclasses) than ``agent``'s, naming the keys that differ;
    ``hint`` is appended to the message."""
    mine = json.loads(json.dumps(agent_config(agent)))
    theirs = {k: meta.get(k) for k in mine}
    if mine != theirs:
        diff = sorted(k for k in mine if mine[k] != theirs[k])
        raise FileFormatError(f"{path}: saved from an agent with another configuration (differs in {diff}){hint}")


def restore_agent(agent, path) -> dict:
    """Load the saved state of ``path`` into ``agent`` in place (resuming from a checkpoint).

    Parameters
    ----------
    agent : neurocausal.agent.Agent
        Built with the configuration the file was saved from (`agent_config`: seed, joint
        limits, parameter dataclasses).
    path : str or path-like

    Returns
    -------
    dict
        The file's metadata.

    Raises
    ------
    FileNotFoundError, FileFormatError
        A bad file, or one saved from another configuration; ``agent`` is then left
        untouched.
    """
    meta, arrays = read_agent_file(path)
    _check_agent_config(agent, meta, path, "; remove the file or use the matching configuration")
    _apply(agent, meta, arrays, path)
    return meta


# -- stage 2: GraspLearner --------------------------------------------------------------------
def file_kind(path) -> str:
    """What a saved file holds: ``"agent"`` (stage 1; every format-1 file) or
    ``"grasp_learner"`` (stage 2). Reads and checks the whole file (`read_agent_file`)."""
    return read_agent_file(path)[0]["kind"]


def _learner_configs(meta: dict, path) -> dict:
    from neurocausal.circuits.dopamine import VTAParams
    from neurocausal.grasp import GraspParams

    g = meta["grasp"]
    try:
        out = {"params": _from_dict(GraspParams, g["params"], f"{path}: grasp.params"),
               "critic_params": _from_dict(VTAParams, g["critic_params"], f"{path}: grasp.critic_params"),
               "removal_distance": g.get("removal_distance")}
    except KeyError as err:
        raise FileFormatError(f"{path}: the grasp section lacks {err}") from None
    rd = out["removal_distance"]
    if rd is not None and (isinstance(rd, bool) or not isinstance(rd, (int, float)) or not np.isfinite(rd) or rd <= 0):
        raise FileFormatError(f"{path}: grasp.removal_distance is {rd!r}, expected a positive number (m)")
    for name in ("rng_state",):
        try:
            np.random.default_rng(0).bit_generator.state = g[name]
        except (KeyError, TypeError, ValueError) as err:
            raise FileFormatError(f"{path}: bad grasp exploration generator state ({err})") from None
    for name, st in (g.get("generators") or {}).items():
        try:
            np.random.default_rng(0).bit_generator.state = st
        except (TypeError, ValueError) as err:
            raise FileFormatError(f"{path}: bad generator state of grasp.{name} ({err})") from None
    return out


def _apply_learner(learner, meta: dict, arrays: dict, cfg: dict, path) -> None:
    """Write the saved stage-2 state into a freshly built learner (checks first)."""
    from neurocausal.circuits.dopamine import VTA

    g = meta["grasp"]
    v = arrays.get("grasp.critic.v")
    if v is None:
        raise FileFormatError(f"{path}: array 'grasp.critic.v' is missing")
    if v.shape != np.shape(learner.critic.v) or v.dtype.kind != "f" or not np.all(np.isfinite(v)):
        raise FileFormatError(f"{path}: array 'grasp.critic.v' has shape {v.shape} / non-finite values; the F5 goal "
                              f"code implies {np.shape(learner.critic.v)}")
    for name in g.get("array_state") or []:
        if f"grasp.state.{name}" not in arrays:
            raise FileFormatError(f"{path}: array 'grasp.state.{name}' is missing")
    state = g.get("state") or {}
    if not isinstance(state, dict):
        raise FileFormatError(f"{path}: grasp.state is not an object")
    # everything checked: write
    if learner.critic.params != cfg["critic_params"]:
        learner.critic = VTA(len(v), cfg["critic_params"])
    learner.critic.v[...] = v
    learner.rng.bit_generator.state = g["rng_state"]
    for name, st in (g.get("generators") or {}).items():
        gen = getattr(learner, name, None)
        if isinstance(gen, np.random.Generator):
            gen.bit_generator.state = st
    for name, value in state.items():
        if name in _LEARNER_OBJECTS:
            continue
        setattr(learner, name, value)
    for name in g.get("array_state") or []:
        setattr(learner, name, arrays[f"grasp.state.{name}"].copy())
    rd = cfg["removal_distance"]
    if rd is not None and hasattr(learner, "set_removal_distance"):
        f1p = getattr(getattr(learner.agent.brain, "f1", None), "params", None)
        if getattr(f1p, "removal_distance", None) != rd:
            learner.set_removal_distance(float(rd))


def load_learner(path, *, backend: str | None = None, codegen: str | None = None):
    """Rebuild a saved stage-2 learner (`neurocausal.grasp.GraspLearner`).

    Parameters
    ----------
    path : str or path-like
        A file written by `save_agent` from a learner (``kind = "grasp_learner"``).
    backend, codegen : str, optional
        As in `load_agent`.

    Returns
    -------
    neurocausal.grasp.GraspLearner
        Built with ``GraspLearner(agent, params)`` on the loaded agent (its F2/F4, VTA and
        F5 weights), then given the saved grasp critic, exploration generator, counters
        and training log: with the same world seeds it makes the same attempts as the
        learner that was saved.

    Raises
    ------
    FileNotFoundError, FileFormatError
        Also when the file holds a stage-1 agent only.
    """
    meta, arrays = read_agent_file(path)
    if meta["kind"] == "agent":
        raise FileFormatError(f"{path}: holds a stage-1 agent, not a stage-2 grasp learner "
                              "(train one with `neurocausal train --stage grasp --from FILE`)")
    return _build_learner(meta, arrays, path, backend, codegen)


def _build_learner(meta, arrays, path, backend, codegen):
    from neurocausal.grasp import GraspLearner

    cfg = _learner_configs(meta, path)
    agent = _build_agent(meta, arrays, path, backend, codegen)
    learner = GraspLearner(agent, cfg["params"])
    if learner.f5 is not agent.brain.f5:        # pragma: no cover - GraspLearner must reuse the built F5
        raise FileFormatError(f"{path}: GraspLearner rebuilt F5; the saved F5 weights would be lost")
    _apply_learner(learner, meta, arrays, cfg, path)
    return learner


def load(path, *, backend: str | None = None, codegen: str | None = None):
    """Whatever the file holds: an `Agent` (stage 1), a `GraspLearner` (stage 2) or a
    `CausativeLearner` (stage 3)."""
    kind = file_kind(path)
    if kind == "causative_learner":
        return load_causative(path, backend=backend, codegen=codegen)
    if kind == "grasp_learner":
        return load_learner(path, backend=backend, codegen=codegen)
    return load_agent(path, backend=backend, codegen=codegen)


def restore_learner(learner, path) -> dict:
    """Load a stage-2 checkpoint into ``learner`` in place (its agent too).

    Parameters
    ----------
    learner : neurocausal.grasp.GraspLearner
        With the agent configuration and the ``GraspParams`` the file was saved with.
    path : str or path-like

    Returns
    -------
    dict
        The file's metadata.

    Raises
    ------
    FileNotFoundError, FileFormatError
        A bad file, a stage-1 file, or another configuration; nothing is changed then.
    """
    meta, arrays = read_agent_file(path)
    if meta["kind"] != "grasp_learner":
        raise FileFormatError(f"{path}: a stage-1 agent, not a stage-2 checkpoint")
    cfg = _learner_configs(meta, path)
    if cfg["params"] != learner.params:
        raise FileFormatError(f"{path}: saved from a learner with other GraspParams; remove the file or use the "
                              "matching parameters")
    _check_agent_config(learner.agent, meta, path)
    _check_arrays(learner.agent, meta, arrays, path)
    _apply(learner.agent, meta, arrays, path)
    _apply_learner(learner, meta, arrays, cfg, path)
    return meta


# -- stage 3: CausativeLearner ----------------------------------------------------------------
# A stage-3 learner composes many areas (F5's causative map, mPFC critics, AIP, dlPFC, the
# recognition pathway) whose classes are still growing: its learned state is saved
# generically, by walking its attributes (arrays, generators and counters, addressed by
# their attribute path), and written back into a freshly built learner of the same
# parameters. What is saved is listed in the file; a path the new learner lacks is refused.
_CAUSATIVE_SKIP = ("grasp", "agent")          # saved through the stage-2 section
_WALK_DEPTH = 5


def is_causative(obj) -> bool:
    """Whether ``obj`` is a stage-3 learner (`neurocausal.causative.CausativeLearner`)."""
    return all(hasattr(obj, k) for k in ("grasp", "cmap", "params", "agent"))


def _walk_state(obj, prefix: str, depth: int, out: dict, seen: set) -> None:
    """Collect ``path -> value`` for the learned state under ``obj``: float/int arrays,
    generators, and int/float counters (on objects that are not frozen dataclasses)."""
    if depth > _WALK_DEPTH or id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, dict):
        items = [(str(k), v) for k, v in obj.items() if isinstance(k, (str, int))]
        frozen = True
    elif isinstance(obj, (list, tuple)):
        items = [(str(i), v) for i, v in enumerate(obj)]
        frozen = True
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        items = [(f.name, getattr(obj, f.name)) for f in dataclasses.fields(obj)]
        frozen = True        # parameters: rebuilt from the saved configuration
    elif hasattr(obj, "__dict__"):
        items = list(vars(obj).items())
        frozen = False
    else:
        return
    for name, value in items:
        if name.startswith("_"):
            continue
        path = f"{prefix}{name}"
        mod = type(value).__module__ or ""
        if mod.startswith(("brian2", "matplotlib")):
            continue
        if isinstance(value, np.ndarray):
            if value.dtype.kind in "fiu" and id(value) not in seen:
                seen.add(id(value))
                out[path] = value
        elif isinstance(value, np.random.Generator):
            out[path] = value
        elif isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
            continue
        elif isinstance(value, (int, float, np.integer, np.floating)):
            if not frozen:
                out[path] = value
        elif isinstance(value, (dict, list, tuple)) or hasattr(value, "__dict__"):
            if isinstance(value, (list, tuple)) and value and all(
                    isinstance(v, (dict, str, int, float, bool)) or v is None for v in value):
                continue     # records (a log): kept at the top level only
            _walk_state(value, path + ".", depth + 1, out, seen)


def _causative_payload(cl) -> tuple[dict, dict]:
    state, arrays, generators, counters = {}, {}, {}, {}
    found: dict = {}
    seen = {id(getattr(cl, k, None)) for k in _CAUSATIVE_SKIP}
    for name, value in vars(cl).items():
        if name in _CAUSATIVE_SKIP or name.startswith("_") or name == "params":
            continue
        j = _jsonable_or_none(value) if isinstance(value, (list, dict)) and name in ("log", "history") else None
        if j is not None:
            state[name] = j
            continue
        _walk_state(value, f"{name}.", 1, found, seen) if not isinstance(value, (np.ndarray, np.random.Generator,
                                                                                int, float)) else None
        if isinstance(value, (np.ndarray, np.random.Generator, int, float)) and not isinstance(value, bool):
            found[name] = value
    for path, value in found.items():
        if isinstance(value, np.ndarray):
            arrays[f"causative.{path}"] = np.asarray(value)
        elif isinstance(value, np.random.Generator):
            generators[path] = value.bit_generator.state
        else:
            counters[path] = value.item() if hasattr(value, "item") else value
    cmap = getattr(cl, "cmap", None)
    recog = getattr(cl, "recognition", None)
    section = {
        "params": _to_jsonable(cl.params),
        "map_params": _to_jsonable(getattr(cmap, "params", None)),
        "recognition_params": _to_jsonable(getattr(recog, "params", None)),
        "object_names": list(getattr(cl, "object_names", ())),
        "generators": generators,
        "counters": counters,
        "state": state,
    }
    return section, arrays


_TRANSIENT = object()


def _resolve_parent(root, path: str):
    """The object holding the last attribute of ``path`` in ``root``; `_TRANSIENT` when a
    holder on the way is None (state that exists only during or after an attempt); None
    when the path does not exist at all, or the attribute is not None."""
    *head, last = path.split(".")
    obj = root
    for part in head:
        try:
            obj = obj[part if isinstance(obj, dict) else int(part)] if isinstance(obj, (dict, list, tuple)) \
                else getattr(obj, part)
        except (KeyError, IndexError, ValueError, AttributeError):
            return None
        if obj is None:
            return _TRANSIENT
    if isinstance(obj, dict):
        return obj if obj.get(last, 0) is None else None
    return obj if hasattr(obj, last) and getattr(obj, last) is None else None


def _set_path(root, path: str, value) -> None:
    *head, last = path.split(".")
    obj = root
    for part in head:
        obj = obj[part if isinstance(obj, dict) else int(part)] if isinstance(obj, (dict, list, tuple)) else getattr(obj, part)
    if isinstance(obj, dict):
        obj[last] = value
    else:
        setattr(obj, last, value)


def load_causative(path, *, backend: str | None = None, codegen: str | None = None):
    """Rebuild a saved stage-3 learner (`neurocausal.causative.CausativeLearner`).

    Parameters
    ----------
    path : str or path-like
        A file written by `save_agent` from a causative learner (``kind =
        "causative_learner"``).
    backend, codegen : str, optional
        As in `load_agent`.

    Returns
    -------
    neurocausal.causative.CausativeLearner
        Built on the loaded stage-2 learner with the saved parameters, then given every
        saved array (the causative map, the critics, AIP, ...), generator and counter, and
        its log: on the rate twin it makes the same attempts as the learner that was saved.

    Raises
    ------
    FileNotFoundError, FileFormatError
        A bad file, another kind, or saved state this version's learner has no place for.
    """
    from neurocausal.causative import CausativeLearner, CausativeParams
    from neurocausal.circuits.premotor import CausativeMapParams
    from neurocausal.circuits.recognition import RecognitionParams

    meta, arrays = read_agent_file(path)
    if meta["kind"] != "causative_learner":
        raise FileFormatError(f"{path}: holds a {meta['kind'].replace('_', ' ')}, not a stage-3 causative learner "
                              "(train one with `neurocausal train --stage causative --from GRASP.npz`)")
    c = meta.get("causative")
    if not isinstance(c, dict):
        raise FileFormatError(f"{path}: the 'causative' section is missing")
    try:
        params = _from_dict(CausativeParams, c["params"], f"{path}: causative.params")
        mpd = c.get("map_params")
        if isinstance(mpd, dict) and "posture" not in mpd:
            # written before the map had a posture stage: its four waypoint stages
            mpd = {**mpd, "posture": False}
        mp = None if mpd is None else _from_dict(CausativeMapParams, mpd, f"{path}: causative.map_params")
        rp = None if c.get("recognition_params") is None else _from_dict(RecognitionParams, c["recognition_params"],
                                                                         f"{path}: causative.recognition_params")
        names = tuple(c["object_names"])
    except KeyError as err:
        raise FileFormatError(f"{path}: the causative section lacks {err}") from None
    grasp = _build_learner(meta, arrays, path, backend, codegen)
    cl = CausativeLearner(grasp, names, params, map_params=mp, recognition_params=rp)
    _apply_causative(cl, c, arrays, path)
    return cl


def _apply_causative(cl, c: dict, arrays: dict, path) -> None:
    """Check every saved path against the fresh learner, then write (nothing on a mismatch)."""
    fresh: dict = {}
    seen = {id(getattr(cl, k, None)) for k in _CAUSATIVE_SKIP}
    for name, value in vars(cl).items():
        if name in _CAUSATIVE_SKIP or name.startswith("_") or name == "params":
            continue
        if isinstance(value, (np.ndarray, np.random.Generator, int, float)) and not isinstance(value, bool):
            fresh[name] = value
        elif not isinstance(value, (list, dict)) or name not in ("log", "history"):
            _walk_state(value, f"{name}.", 1, fresh, seen)
    writes, places = [], []
    for key, saved in arrays.items():
        if not key.startswith("causative."):
            continue
        p = key[len("causative."):]
        target = fresh.get(p)
        if target is None:
            where = _resolve_parent(cl, p)
            if where is _TRANSIENT:
                continue        # working state of the last attempt (its holder is None afresh)
            if where is not None:
                places.append((p, saved))         # an attribute that is None until first use
                continue
        if not isinstance(target, np.ndarray) or target.shape != saved.shape:
            raise FileFormatError(f"{path}: saved array {key!r} {saved.shape} has no matching place in this "
                                  f"CausativeLearner ({None if target is None else getattr(target, 'shape', type(target))})")
        if saved.dtype.kind == "f" and not np.all(np.isfinite(saved)):
            raise FileFormatError(f"{path}: array {key!r} holds non-finite values")
        writes.append((target, saved))
    for p, st in (c.get("generators") or {}).items():
        g = fresh.get(p)
        if not isinstance(g, np.random.Generator):
            raise FileFormatError(f"{path}: saved generator {p!r} has no place in this CausativeLearner")
        try:
            np.random.default_rng(0).bit_generator.state = st
        except (TypeError, ValueError) as err:
            raise FileFormatError(f"{path}: bad generator state {p!r} ({err})") from None
    for p, v in (c.get("counters") or {}).items():
        if p not in fresh or isinstance(v, bool) or not isinstance(v, (int, float)):
            raise FileFormatError(f"{path}: saved counter {p!r} = {v!r} has no place in this CausativeLearner")
    # all checked: write
    for target, saved in writes:
        target[...] = saved
    for p, saved in places:
        _set_path(cl, p, saved.copy())
    for p, st in (c.get("generators") or {}).items():
        fresh[p].bit_generator.state = st
    for p, v in (c.get("counters") or {}).items():
        _set_path(cl, p, type(fresh[p])(v) if isinstance(fresh[p], (int, float)) else v)
    for name, v in (c.get("state") or {}).items():
        setattr(cl, name, v)


def restore_causative(cl, path) -> dict:
    """Load a stage-3 checkpoint into ``cl`` in place (its stage-2 learner and agent too).

    Parameters
    ----------
    cl : neurocausal.causative.CausativeLearner
        Built with the parameters and agent configuration the file was saved with.
    path : str or path-like

    Returns
    -------
    dict
        The file's metadata.

    Raises
    ------
    FileNotFoundError, FileFormatError
        A bad file, another kind, or another configuration; nothing is changed then.
    """
    meta, arrays = read_agent_file(path)
    if meta["kind"] != "causative_learner":
        raise FileFormatError(f"{path}: a {meta['kind'].replace('_', ' ')}, not a stage-3 checkpoint")
    c = meta.get("causative") or {}
    if c.get("params") != json.loads(json.dumps(_to_jsonable(cl.params))):
        raise FileFormatError(f"{path}: saved from a learner with other CausativeParams; remove the file or use the "
                              "matching parameters")
    cfg = _learner_configs(meta, path)
    if cfg["params"] != cl.grasp.params:
        raise FileFormatError(f"{path}: saved from a stage-2 learner with other GraspParams")
    _check_agent_config(cl.agent, meta, path)
    _check_arrays(cl.agent, meta, arrays, path)
    _apply(cl.agent, meta, arrays, path)
    _apply_learner(cl.grasp, meta, arrays, cfg, path)
    _apply_causative(cl, c, arrays, path)
    return meta
