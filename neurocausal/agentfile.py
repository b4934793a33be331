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
``checksum``
    SHA-256 (hex, as ``uint8``) over the name, dtype, shape and bytes of every other array.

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

__all__ = ["FORMAT", "FORMAT_VERSION", "save_agent", "load_agent", "read_agent_file", "restore_agent",
           "agent_config"]

FORMAT = "neurocausal.agent"
FORMAT_VERSION = 1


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
def save_agent(agent, path, *, history=None, stages=None, compress: bool = True) -> pathlib.Path:
    """Write ``agent`` to one ``.npz`` file, atomically (readers see the old file or the whole
    new one, never a partial write).

    Parameters
    ----------
    agent : neurocausal.agent.Agent
    path : str or path-like
    history : dict, optional
        Training history to keep with the agent (JSON-able); default ``agent.history`` if the
        agent has one.
    stages : sequence of str, optional
        Stages the agent has been trained on; default ``agent.stages`` if present, else
        ``["touch"]`` once it has made an attempt.
    compress : bool
        Deflate the arrays (default; the learned maps are sparse, about 10x smaller).

    Returns
    -------
    pathlib.Path
    """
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
        "versions": versions(),
        "saved_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "arrays": {k: {"shape": list(v.shape), "dtype": v.dtype.str} for k, v in arrays.items()},
    }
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
    if meta.get("format_version") != FORMAT_VERSION:
        made_by = (meta.get("versions") or {}).get("neurocausal")
        raise FileFormatError(f"{path}: agent file format version {meta.get('format_version')!r} (written by neurocausal "
                              f"{made_by}); this neurocausal reads version {FORMAT_VERSION}")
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
        With ``history`` (the saved training history or None) and ``stages`` set.

    Raises
    ------
    FileNotFoundError, FileFormatError
    """
    from neurocausal.agent import Agent

    meta, arrays = read_agent_file(path)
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


def restore_agent(agent, path) -> dict:
    """Load the saved state of ``path`` into ``agent`` in place (resuming from a checkpoint).

    The file must have been saved from an agent with the same configuration
    (`agent_config`); otherwise `FileFormatError` and ``agent`` is left untouched.

    Returns
    -------
    dict
        The file's metadata.
    """
    meta, arrays = read_agent_file(path)
    mine = json.loads(json.dumps(agent_config(agent)))
    theirs = {k: meta.get(k) for k in mine}
    if mine != theirs:
        diff = sorted(k for k in mine if mine[k] != theirs[k])
        raise FileFormatError(f"{path}: saved from an agent with another configuration (differs in {diff}); "
                              "remove the file or use the matching configuration")
    _apply(agent, meta, arrays, path)
    return meta
