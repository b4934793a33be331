"""Probes of the learning itself (issue 19, item 6): the eligibility trace c(t), the dopamine
trace d(t) and the weight w(t) of a sample of plastic synapses during one attempt, and the
weight change of the attempt (thesis §4.2.3 with reward-modulated STDP, Izhikevich 2007).

`LearningRecorder` is handed to `SpikingMap.recording(learning=...)`. While the block runs it
logs what the plastic synapses see — each network run (its spike records), each `elapse` (the
movement, when the map is not run), each dopamine release — and a brian2 ``StateMonitor``
records ``w, c, d, tlast`` of a fixed, seeded random sample of synapses during every run.

Why a replay besides the monitor. `RewardModulatedSTDP` integrates every synapse lazily and
exactly at its own events (no clock-driven update), so what brian2 stores between two events
is the value at the last event: a monitor sees a staircase. The true value at time t follows
from the closed form of the rule (`RewardModulatedSTDP.catch_up`),

.. math:: c(t) = c_k e^{-(t - t_k)/\\tau_c},\\quad d(t) = d_k e^{-(t - t_k)/\\tau_d},\\quad
          w(t) = w_k + \\eta c_k d_k \\tau_{cd} (1 - e^{-(t - t_k)/\\tau_{cd}})

with :math:`(t_k, w_k, c_k, d_k)` the stored state (``tlast``), which is how the monitored
samples are corrected. And the synapses that changed most are known only after the attempt
(2.56 million synapses in F2/F4 cannot all be monitored), so their traces are *replayed*:
from the state at the start of the recording, the recorded spikes of their pre and post
neurons and the release times, the rule's event code is run again in numpy for those
synapses only. The replay is checked against brian2 twice per probe: its final weights
against the network's (``meta["replay_max_error"]``) and, for the monitored sample, its
trace against the monitor (tests/test_probe_learning.py).

Time is episode time (movement onset at 0): the runs made before the first `elapse` are the
planning window, ending at 0; an `elapse` moves the plasticity's clock without stepping the
network (the movement, and the silence after a reward window), so episode time is the
network's time plus the elapsed silences.
"""
from __future__ import annotations

import numpy as np

from .errors import ParameterError, check_int, check_positive

__all__ = ["LearningRecorder", "LEARNING_ARRAYS"]

# arrays of a learning record (`Probe.learning`), with the axis each one is indexed by
LEARNING_ARRAYS = {"t": ("T",), "c": ("S", "T"), "d": ("S", "T"), "w": ("S", "T"), "pre": ("S",), "post": ("S",),
                   "synapse": ("S",), "is_top": ("S",), "is_random": ("S",), "dw": ("S",), "monitor_t": ("M",),
                   "monitor_synapse": ("R",), "monitor_c": ("R", "M"), "monitor_d": ("R", "M"), "monitor_w": ("R", "M")}
_STATE = ("w", "c", "d", "apre", "apost", "tlast")


class LearningRecorder:
    """Records the plasticity of one `SpikingMap` during a `recording` block.

    Parameters
    ----------
    n_top : int >= 0
        Synapses with the largest :math:`|\\Delta w|` of the attempt whose traces are kept
        (replayed; only synapses that changed).
    n_random : int >= 0
        Size of the fixed random sample (uniform over all synapses, drawn from ``seed``),
        monitored in brian2 and replayed.
    record_dt : float, s
        Sampling step of the traces and of the ``StateMonitor`` (default 1 ms: two steps of
        the network's 0.5 ms clock; the STDP window is 20 ms, c and d decay over 1 and 0.2 s).
    seed : int
        Seed of the random sample.
    changed_atol : float >= 0
        A synapse counts as changed when :math:`|\\Delta w| >` this.
    area : str
        Name of the map's area (labels only).
    monitor : array_like of int, optional
        Further synapses (indices ``pre * n_post + post``) to monitor and replay besides the
        random sample (e.g. those of the most active input).
    """

    def __init__(self, n_top: int = 20, n_random: int = 20, record_dt: float = 1e-3, seed: int = 0,
                 changed_atol: float = 0.0, area: str = "F2/F4", monitor=None):
        self.n_top = check_int("LearningRecorder.n_top", n_top, low=0)
        self.n_random = check_int("LearningRecorder.n_random", n_random, low=0)
        self.record_dt = check_positive("LearningRecorder.record_dt", record_dt)
        self.seed = check_int("LearningRecorder.seed", seed, low=0)
        self.changed_atol = check_positive("LearningRecorder.changed_atol", changed_atol, allow_zero=True)
        self.area = str(area)
        self.extra = np.unique(np.asarray([] if monitor is None else monitor, dtype=np.int64))
        self.monitored = self.random = np.zeros(0, dtype=np.int64)
        self.ops: list = []
        self._started = False

    # -- hooks called by SpikingMap ----------------------------------------------------------
    def start(self, spk) -> None:
        """Snapshot the synapses and draw the monitored sample (`SpikingMap.recording`)."""
        if self._started:
            raise ParameterError("LearningRecorder.start", "started twice", "one recording per recorder")
        if spk.plasticity is None:
            raise ParameterError("LearningRecorder.spk", spk, "a SpikingMap with plasticity")
        if spk.map.spiking.dt > self.record_dt + 1e-12:
            raise ParameterError("LearningRecorder.record_dt", self.record_dt, f">= the network's dt {spk.map.spiking.dt}")
        self._started = True
        self.rule, self.n_pre, self.n_post = spk.plasticity, spk.map.n_pre, spk.map.n_post
        self.dt = float(spk.map.spiking.dt)
        n_syn = self.n_pre * self.n_post
        self.state0 = {k: np.asarray(getattr(spk.syn, k + "_")[:], dtype=float).copy() for k in _STATE}
        self.t_net0 = spk.t
        self.w_before = spk.map.weights.copy()
        self._w_last = self.w_before.copy()
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 19, 6]))
        self.random = np.sort(rng.choice(n_syn, size=min(self.n_random, n_syn), replace=False)).astype(np.int64)
        if len(self.extra) and (self.extra.min() < 0 or self.extra.max() >= n_syn):
            raise ParameterError("LearningRecorder.monitor", self.extra[:5].tolist(), f"synapse indices < {n_syn}")
        self.monitored = np.union1d(self.random, self.extra).astype(np.int64)

    def op(self, spk, kind: str, **info) -> None:
        """Log one operation on the plastic synapses: ``run`` (with its record), ``elapse``,
        ``dopamine`` (between runs) or ``release`` (the VTA spike of the next run)."""
        change = None
        if kind != "release":
            W = spk.map.weights
            change = float(np.abs(W - self._w_last).sum())
            self._w_last[...] = W
        if kind == "run" and info.get("rec") is None:
            raise ParameterError("LearningRecorder.op", "an unrecorded run", "runs recorded inside the block")
        self.ops.append({"kind": kind, "change": change, **info})

    # -- the record ----------------------------------------------------------------------------
    def timeline(self) -> list:
        """The logged operations with their episode times (``t_start``, ``t_end``, s)."""
        first = next((k for k, o in enumerate(self.ops) if o["kind"] == "elapse"), len(self.ops))
        v = -sum(o["duration"] for o in self.ops[:first] if o["kind"] == "run")
        out = []
        for o in self.ops:
            span = o.get("duration", 0.0) if o["kind"] == "run" else o.get("seconds", 0.0) if o["kind"] == "elapse" else 0.0
            out.append({**o, "t_start": v, "t_end": v + span})
            v += span
        return out

    def finish(self, spk) -> dict:
        """The learning record of the block (`neurocausal.probe.Probe.learning`)."""
        if not self._started:
            raise ParameterError("LearningRecorder.finish", "not started", "a recorder passed to SpikingMap.recording")
        ops = self.timeline()
        t_begin = ops[0]["t_start"] if ops else 0.0
        t_end = max([o["t_end"] for o in ops] + [t_begin])
        dW = spk.map.weights - self.w_before                     # (n_post, n_pre)
        dwf = dW.T.ravel()                                        # synapse order (i-major)
        absd = np.abs(dwf)
        summary = {"n_synapses": int(dwf.size), "total_abs_dw": float(absd.sum()), "max_abs_dw": float(absd.max(initial=0.0)),
                   "max_dw": float(dwf.max(initial=0.0)), "min_dw": float(dwf.min(initial=0.0)),
                   "n_changed": int((absd > self.changed_atol).sum()), "n_potentiated": int((dwf > self.changed_atol).sum()),
                   "n_depressed": int((dwf < -self.changed_atol).sum()), "changed_atol": self.changed_atol,
                   "w_mean_before": float(self.w_before.mean()), "w_mean_after": float(spk.map.weights.mean())}
        top = np.zeros(0, dtype=np.int64)
        if self.n_top and dwf.size:
            k = min(self.n_top, dwf.size)
            top = np.argpartition(-absd, k - 1)[:k]
            top = top[np.argsort(-absd[top], kind="stable")]
            top = top[absd[top] > self.changed_atol].astype(np.int64)
        sample = np.concatenate([top, self.monitored[~np.isin(self.monitored, top)]])
        grid = t_begin + self.record_dt * np.arange(int(np.floor((t_end - t_begin) / self.record_dt + 1e-9)) + 1)
        traces = np.zeros((3, len(sample), len(grid)))
        w_end = np.zeros(len(sample))
        for s, syn in enumerate(sample):
            tv, st = self._replay(int(syn), ops)
            traces[:, s] = self._sample(tv, st, grid)
            w_end[s] = st[-1, 0]
        err = float(np.abs(w_end - dwf[sample] - self.w_before.T.ravel()[sample]).max(initial=0.0))
        mon = self._monitor(ops)
        rec = {"t": grid, "c": traces[1], "d": traces[2], "w": traces[0],
               "pre": sample // self.n_post, "post": sample % self.n_post, "synapse": sample,
               "is_top": np.isin(sample, top), "is_random": np.isin(sample, self.random), "dw": dwf[sample].copy(),
               **mon, "summary": summary,
               "ops": [{"kind": o["kind"], "t_start": float(o["t_start"]), "t_end": float(o["t_end"]),
                        "total_abs_dw": o["change"], **({"amount": float(o["amount"])} if "amount" in o else {})}
                       for o in ops],
               "meta": {"area": self.area, "n_pre": int(self.n_pre), "n_post": int(self.n_post), "n_top": self.n_top,
                        "n_random": self.n_random, "record_dt_s": self.record_dt, "seed": self.seed,
                        "replay_max_error": err, "traces": "replayed from the recorded spikes (exact closed form)",
                        "monitor": "brian2 StateMonitor of the random sample, corrected from tlast (when='start')",
                        "rule": {k: getattr(self.rule, k) for k in ("tau_c", "tau_d", "tau_plus", "tau_minus", "a_plus",
                                                                    "a_minus", "learning_rate", "w_max", "c_max", "bound",
                                                                    "teacher_forcing", "recall_eligibility", "pre_gate",
                                                                    "pre_depression")}}}
        return rec

    # -- replay (the rule's event code in numpy, for one synapse) ----------------------------
    def _replay(self, syn: int, ops: list) -> tuple:
        """``(times, states)``: the synapse's state ``(w, c, d)`` after each of its events and
        catch-ups, in episode time, from the recording's start."""
        R = self.rule
        i, j = divmod(syn, self.n_post)
        x = {k: float(self.state0[k][syn]) for k in _STATE}
        t_first = ops[0]["t_start"] if ops else 0.0
        tv = t_first - (self.t_net0 - x["tlast"])     # the stored state's time, episode time
        w, c, d, apre, apost = x["w"], x["c"], x["d"], x["apre"], x["apost"]
        times, states = [tv], [(w, c, d)]

        def catch_up(t):
            nonlocal w, c, d, apre, apost, tv
            s = t - tv
            if s > 0:
                w, c, d = (float(v) for v in R.advance(w, c, d, s))
                apre *= np.exp(-s / R.tau_plus)
                apost *= np.exp(-s / R.tau_minus)
                tv = t

        pending = 0.0
        for o in ops:
            if o["kind"] == "release":
                pending += o["amount"]
                continue
            if o["kind"] == "dopamine":
                catch_up(o["t_start"])
                d += o["amount"]
            elif o["kind"] == "elapse":
                catch_up(o["t_end"])
            elif o["kind"] == "run":
                rec = o["rec"]
                on = 1.0 if o.get("stdp", True) else 0.0   # a plan window without recall_eligibility
                steps = lambda g, n: np.round(rec[g]["t"][rec[g]["i"] == n] / self.dt).astype(np.int64)  # noqa: E731
                ev = ([(0, 0, "da")] if pending else []) + [(k, 1, "pre") for k in steps("inp", i)] \
                    + [(k, 2, "post") for k in steps("out", j)]
                for k, _, kind in sorted(ev):
                    catch_up(o["t_start"] + k * self.dt)
                    if kind == "da":
                        d += pending
                    elif kind == "pre":
                        apre += R.a_plus
                        dep = apost * w / R.w_max if R.bound == "soft" else apost
                        dep -= R.pre_depression * w / R.w_max
                        c = min(max(c + on * dep, -R.c_max), R.c_max)
                    else:
                        apost -= R.a_minus
                        pot = apre * (1 - w / R.w_max) if R.bound == "soft" else apre
                        c = min(max(c + on * pot, -R.c_max), R.c_max)
                    times.append(tv)
                    states.append((w, c, d))
                pending = 0.0
                catch_up(o["t_end"])
            times.append(tv)
            states.append((w, c, d))
        return np.asarray(times), np.asarray(states)

    def _sample(self, tv, st, grid) -> np.ndarray:
        """``(w, c, d)`` at the grid times from the event states, each time just before the
        events of its own step (a ``StateMonitor``'s ``when='start'``)."""
        k = np.clip(np.searchsorted(tv, grid - 1e-9, side="right") - 1, 0, len(tv) - 1)
        s = np.maximum(grid - tv[k], 0.0)
        return np.stack(self.rule.advance(st[k, 0], st[k, 1], st[k, 2], s))

    def _monitor(self, ops: list) -> dict:
        """The StateMonitor samples of every run, corrected from ``tlast`` to their own time."""
        ts, cs, ds, ws = [], [], [], []
        for o in ops:
            st = o["kind"] == "run" and o["rec"].get("state")
            if not st:
                continue
            t_net = o["t0"] + st["t"]
            s = np.maximum(t_net[None, :] - st["tlast"], 0.0)
            ts.append(o["t_start"] + st["t"])
            w, c, d = self.rule.advance(st["w"], st["c"], st["d"], s)
            ws.append(w), cs.append(c), ds.append(d)
        n = len(self.monitored)
        cat = lambda xs: np.concatenate(xs, axis=1) if xs else np.zeros((n, 0))  # noqa: E731
        return {"monitor_t": np.concatenate(ts) if ts else np.zeros(0), "monitor_synapse": self.monitored.copy(),
                "monitor_c": cat(cs), "monitor_d": cat(ds), "monitor_w": cat(ws)}

    def runs(self) -> list:
        """``(record, t_start)`` of every logged run, in episode time."""
        return [(o["rec"], o["t_start"]) for o in self.timeline() if o["kind"] == "run"]
