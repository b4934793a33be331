"""Saved agents: one ``.npz`` file that loads back to an agent behaving identically.

The file is a numpy ``.npz`` archive (a zip of ``.npy`` arrays, read with
``allow_pickle=False``, so loading a file never runs code from it):

``meta``
    UTF-8 JSON as a ``uint8`` array: ``format`` (``"neurocausal.agent"``),
    ``format_version``, ``kind`` (`KINDS`), the agent's ``seed`` and ``joint_limits``, its
    configuration (the frozen dataclasses ``brain_config``, ``exploration``, ``training``,
    ``f5_params`` as dicts), the stage-1 state (``rng_state``, ``counters``, ``memory``,
    ``spiking_runs``, ``stages``, ``history``), the ``grasp`` and ``causative`` sections of
    a stage-2 or stage-3 learner, ``versions()``, ``saved_at``, and the name, shape and
    dtype of every array.
``f2f4.weights``, ``vta.v``, ``f5.maps.<i>``, ``f5.parallel``
    The brain's learned maps: V1 -> F2/F4 (thesis §4.2.3), the VTA critic (§4.1.2), the F5
    perturbation map of stage 2 (§4.3.3).
``memory.pre``, ``memory.post``, ``memory.score``, ``memory.q``, ``memory.centroid``, ``reaches.centroid``, ``reaches.q``
    The replay window (§4.1.1), oldest first, and the motor repertoire.
``grasp.<path>``, ``grasp.state.<name>`` (a `GraspLearner`)
    Its parts' arrays (``grasp.critic.v``: mPFC's expected grasp reward, §4.3.4) and its own.
``causative.<path>`` (a `CausativeLearner`)
    Every array it declares (the causative map, the mPFC critics, AIP, ...).
``checksum``
    SHA-256 (hex, as ``uint8``) over the name, dtype, shape and bytes of every other array.

What is kept is what each class declares in ``_state`` (`neurocausal.state`); the sections
are written and read by `neurocausal.agentstate`. A stage-2 or stage-3 file holds the agent
too, so `load_agent` and `load_learner` read it as well. Format-1 files (stage 1 only, no
``kind``) are still read.

A file that cannot be read, fails its checksum, has another format version, holds an entry
its class does not declare, lacks one it declares, or holds arrays whose shapes disagree
with its configuration raises `FileFormatError`; the object is built and checked
completely before it is returned, so a bad file never gives a half-loaded agent.
"""
from __future__ import annotations

import hashlib
import io
import json
import pathlib
import time

import numpy as np

from . import agentstate as _sections
from .agentstate import from_dict as _from_dict
from .agentstate import to_jsonable as _to_jsonable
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


# -- configuration <-> JSON -------------------------------------------------------------------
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


# -- what is saved --------------------------------------------------------------------------
def is_learner(obj) -> bool:
    """Whether ``obj`` is a stage-2 learner (a `neurocausal.grasp.GraspLearner`) rather than
    an `Agent`."""
    from neurocausal.grasp import GraspLearner

    return isinstance(obj, GraspLearner)


def is_causative(obj) -> bool:
    """Whether ``obj`` is a stage-3 learner (`neurocausal.causative.CausativeLearner`)."""
    from neurocausal.causative import CausativeLearner

    return isinstance(obj, CausativeLearner)


def save_agent(agent, path, *, history=None, stages=None, compress: bool = True) -> pathlib.Path:
    """Write an agent, or a stage-2 or stage-3 learner, to one ``.npz`` file, atomically
    (readers see the old file or the whole new one, never a partial write).

    Parameters
    ----------
    agent : neurocausal.agent.Agent, neurocausal.grasp.GraspLearner or neurocausal.causative.CausativeLearner
        A learner is saved with its agent (``kind = "grasp_learner"``) and a causative
        learner with its grasp learner (``"causative_learner"``); `load_learner` rebuilds
        the grasp learner, `load_agent` the agent, `load_causative` the causative learner.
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
    section, arrays = _sections.agent_payload(agent, history, stages)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": "agent", **agent_config(agent), **section}
    if learner is not None:
        if getattr(agent.brain, "f5", None) is not learner.f5:
            raise ParameterError("save_agent.agent", "a GraspLearner whose F5 is not its brain's",
                                 "a learner built with GraspLearner(agent, params)")
        meta["kind"] = "grasp_learner"
        meta["grasp"], extra = _sections.grasp_payload(learner)
        arrays.update(extra)
    if causative is not None:
        if "causative" not in meta["stages"]:
            meta["stages"] = list(meta["stages"]) + ["causative"]
        meta["kind"] = "causative_learner"
        meta["causative"], extra = _sections.causative_payload(causative)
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

    cfg = _sections.agent_configs(meta, path)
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
    _sections.apply_agent(agent, meta, arrays, path)
    return agent


def _check_agent_config(agent, meta: dict, path, hint: str = "") -> None:
    """Refuse a file saved from an agent of another configuration (`agent_config`: seed,
    joint limits, parameter dataclasses) than ``agent``'s, naming the keys that differ;
    ``hint`` is appended to the message."""
    mine = json.loads(json.dumps(agent_config(agent)))
    theirs = {k: meta.get(k) for k in mine}
    try:
        # the file's parameters as this version reads them: fields it predates take their
        # defaults, retired ones are dropped (`agentstate.from_dict`)
        cfg = _sections.agent_configs(meta, path)
        for k in ("brain_config", "exploration", "training", "f5_params"):
            if k in theirs and theirs[k] is not None:
                theirs[k] = json.loads(json.dumps(_to_jsonable(cfg[k])))
    except FileFormatError:
        pass   # compared as saved: the difference is reported below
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
    _sections.apply_agent(agent, meta, arrays, path)
    return meta


# -- stage 2: GraspLearner --------------------------------------------------------------------
def file_kind(path) -> str:
    """What a saved file holds: ``"agent"`` (stage 1; every format-1 file) or
    ``"grasp_learner"`` (stage 2). Reads and checks the whole file (`read_agent_file`)."""
    return read_agent_file(path)[0]["kind"]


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

    cfg = _sections.grasp_configs(meta, path)
    agent = _build_agent(meta, arrays, path, backend, codegen)
    learner = GraspLearner(agent, cfg["params"])
    if learner.f5 is not agent.brain.f5:        # pragma: no cover - GraspLearner must reuse the built F5
        raise FileFormatError(f"{path}: GraspLearner rebuilt F5; the saved F5 weights would be lost")
    _sections.apply_grasp(learner, meta, arrays, cfg, path)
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
    cfg = _sections.grasp_configs(meta, path)
    if cfg["params"] != learner.params:
        raise FileFormatError(f"{path}: saved from a learner with other GraspParams; remove the file or use the "
                              "matching parameters")
    _check_agent_config(learner.agent, meta, path)
    _sections.check_agent(learner.agent, meta, arrays, path)
    _sections.check_grasp(learner, meta, arrays, path)      # all checked before anything is written
    _sections.apply_agent(learner.agent, meta, arrays, path)
    _sections.apply_grasp(learner, meta, arrays, cfg, path)
    return meta


# -- stage 3: CausativeLearner ----------------------------------------------------------------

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
    _sections.apply_causative(cl, c, arrays, path)
    return cl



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
    try:   # the file's parameters as this version reads them (fields it predates: `_absent_fields`)
        saved = _from_dict(type(cl.params), c.get("params"), f"{path}: causative.params")
    except FileFormatError:
        saved = None
    if saved != cl.params:
        raise FileFormatError(f"{path}: saved from a learner with other CausativeParams; remove the file or use the "
                              "matching parameters")
    cfg = _sections.grasp_configs(meta, path)
    if cfg["params"] != cl.grasp.params:
        raise FileFormatError(f"{path}: saved from a stage-2 learner with other GraspParams")
    _check_agent_config(cl.agent, meta, path)
    _sections.check_agent(cl.agent, meta, arrays, path)
    _sections.check_grasp(cl.grasp, meta, arrays, path)
    _sections.check_causative(cl, c, arrays, path)         # all checked before anything is written
    _sections.apply_agent(cl.agent, meta, arrays, path)
    _sections.apply_grasp(cl.grasp, meta, arrays, cfg, path)
    _sections.apply_causative(cl, c, arrays, path)
    return meta
