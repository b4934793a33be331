"""What the recognition pathway reports, and the attention gate on its reward (thesis
§5.1.2-5.1.3, the deictic routine of ch. 6). The pathway itself is
`neurocausal.circuits.recognition.ActionRecognition`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from neurocausal.errors import ParameterError

__all__ = ["RECOGNISED_KINDS", "Recognition", "AttentionGate"]

RECOGNISED_KINDS = ("touch", "grasp", "squash", "bend")


@dataclass
class Recognition:
    """The pathway's response to one observation.

    Attributes
    ----------
    t : (T,) array
        Bin centres, s (episode time).
    rates : dict
        Area -> (T, n) array of per-neuron rates, Hz (binned). Neuron order: STS and PF
        pools (kind-major, then object), F5m pools by kind; see `labels`.
    spikes : dict
        Spiking realisation: area -> (i, t) arrays (neuron index, spike time in s); rate: {}.
    reports : list of dict
        ``{"kind", "object", "onset", "attended", "strength", "event_time", "value",
        "f5m_onset"}``; ``onset`` (s) is when the PF pool crossed the threshold.
    labels : dict
        Area -> list of (kind, object) per neuron (object None for F5m).
    attended, gate, backend, t_end : the conditions of the observation.
    events : list of dict
        The recognised-kind events that were observed.
    """

    t: np.ndarray
    rates: dict
    spikes: dict
    reports: list
    labels: dict
    attended: str | None
    gate: bool
    backend: str
    t_end: float
    events: list = field(default_factory=list)
    pool_rates: dict = field(default_factory=dict)

    def recognised(self, kind: str | None = None, object: str | None = None, attended_only: bool = True) -> list:
        """The reports of ``kind`` on ``object`` (None: any); only attended ones by default."""
        return [r for r in self.reports if (kind is None or r["kind"] == kind)
                and (object is None or r["object"] == object) and (r["attended"] or not attended_only)]

    def to_dict(self, rates: bool = False) -> dict:
        """A JSON-able summary: conditions, reports and phases (``rates=True`` adds the
        binned pool rates, Hz, per area as lists)."""
        d = {"attended": self.attended, "gate": self.gate, "backend": self.backend, "t_end": self.t_end,
             "reports": [dict(r) for r in self.reports],
             "phases": [[n, a, t0, t1, det] for n, a, t0, t1, det in self.phases()]}
        if rates:
            d["t"] = self.t.tolist()
            d["pool_rates"] = {k: v.tolist() for k, v in self.pool_rates.items()}
        return d

    def phases(self) -> list:
        """``[(name, area, t_start, t_end, detail)]`` to add to an `Episode`
        (``episode.add_phase(name, area, t0, t1, **detail)``): "recognise" in STS, PF and F5m
        for each report, and "attention_gate" at the PF onset."""
        out = []
        for r in self.reports:
            t_sts = r["event_time"]
            detail = {"kind": r["kind"], "object": r["object"]}
            out.append(("recognise", "STS", t_sts, r["onset"], dict(detail)))
            out.append(("recognise", "PF", r["onset"], r["end"], dict(detail, strength=r["strength"])))
            if r["f5m_onset"] is not None:
                out.append(("recognise", "F5m", r["f5m_onset"], r["end"], dict(detail)))
            out.append(("attention_gate", "PF", r["onset"], r["onset"],
                        dict(detail, attended=r["attended"], gate=self.gate, passed=bool(r["attended"] or not self.gate))))
        return sorted(out, key=lambda p: p[2])


class AttentionGate:
    """The deictic attention gate on the recognition reward (thesis §5.1.2, ch. 6).

    Parameters
    ----------
    enabled : bool
        True (the thesis): only a recognised event on the attended object rewards. False
        (the ablation): every recognised event rewards, whichever object it happened to —
        observe with ``gate=False`` too, so that PF is not attenuated either.
    """

    def __init__(self, enabled: bool = True):
        if not isinstance(enabled, (bool, np.bool_)):
            raise ParameterError("AttentionGate.enabled", enabled, "True or False")
        self.enabled = bool(enabled)

    def passed(self, recognition: Recognition, attended: str | None = None, effect: str | None = None) -> list:
        """The recognised reports (of kind ``effect`` if given) that pass the gate: those on
        the ``attended`` object (default: the one attended during the observation); with the
        gate disabled, every report."""
        if not isinstance(recognition, Recognition):
            raise ParameterError("AttentionGate.reward.recognition", recognition, "a Recognition")
        if effect is not None and effect not in RECOGNISED_KINDS:
            raise ParameterError("AttentionGate.reward.effect", effect, f"None or one of {RECOGNISED_KINDS}")
        target = recognition.attended if attended is None else attended
        out = []
        for r in recognition.reports:
            if effect is not None and r["kind"] != effect:
                continue
            # oracle_object_name: the gate compares names, not where the object is (issue 18)
            if self.enabled and (target is None or r["object"] != target):
                continue
            out.append(r)
        return out

    def reward(self, recognition: Recognition, attended: str | None = None, effect: str | None = None) -> float:
        """Recognition reward in [0, 1]: the strongest recognised report (of kind ``effect``
        if given) on the ``attended`` object (default: the one attended during the
        observation); 0 if there is none. With the gate disabled, any object counts
        (`passed`)."""
        best = max([float(r["strength"]) for r in self.passed(recognition, attended, effect)], default=0.0)
        return float(np.clip(best, 0.0, 1.0))
