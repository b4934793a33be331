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
        pools (kind-major, then site), F5m pools by kind; see `labels`.
    spikes : dict
        Spiking realisation: area -> (i, t) arrays (neuron index, spike time in s); rate: {}.
    reports : list of dict
        ``{"kind", "site", "retina", "gain", "attended", "onset", "end", "strength",
        "event_time", "value", "extent", "f5m_onset", "object"}``: ``onset`` (s) is when the
        PF pool of ``kind`` at ``site`` (seen at ``retina``) crossed the threshold;
        ``attended``: the site is in the attention spotlight (within about its width of the
        attended place); ``gain``: the site's STS -> PF gain; ``object``: the world's label
        of the event seen there, for records only (neither the gate nor the reward reads it).
    labels : dict
        Area -> list of (kind, site name) per neuron (None for F5m; a site is named after
        the world's label of what was seen there, for plots).
    attended : str or None
        The name of the object attended (a record; the pathway attended to ``attend_at``).
    gate, backend, t_end : the conditions of the observation.
    events : list of dict
        The recognised-kind events that were observed (with their ``site``).
    sites, gains : the sites' retinal places and their STS -> PF gains.
    attend_at : the retinal place attended, or None.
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
    sites: list = field(default_factory=list)
    gains: list = field(default_factory=list)
    attend_at: list | None = None

    def recognised(self, kind: str | None = None, object: str | None = None, attended_only: bool = True) -> list:
        """The reports of ``kind`` (None: any); only those in the attention spotlight by
        default. ``object`` filters by the world's label (analysis of a study, not the
        agent's: the reward never uses it)."""
        return [r for r in self.reports if (kind is None or r["kind"] == kind)
                and (object is None or r["object"] == object) and (r["attended"] or not attended_only)]

    def to_dict(self, rates: bool = False) -> dict:
        """A JSON-able summary: conditions, reports and phases (``rates=True`` adds the
        binned pool rates, Hz, per area as lists)."""
        d = {"attended": self.attended, "gate": self.gate, "backend": self.backend, "t_end": self.t_end,
             "attend_at": self.attend_at, "sites": self.sites, "gains": self.gains,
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
            # PF crossed: the report passed the (neural) gate, at this site's gain
            out.append(("attention_gate", "PF", r["onset"], r["onset"],
                        dict(detail, attended=r["attended"], gate=self.gate, gain=r["gain"], passed=True)))
        return sorted(out, key=lambda p: p[2])


class AttentionGate:
    """The deictic attention gate on the recognition reward (thesis §5.1.2, ch. 6).

    The gate is neural: it is the spatial gain of the STS -> PF drive
    (`neurocausal.circuits.recognition.ActionRecognition.gains`), and the reward is read
    from PF activity alone: the strongest PF report of the effect, wherever it came from.
    An event away from the attended place reaches PF at ``unattended_gain``: with gain 0 it
    leaves PF below threshold and rewards nothing; with gain 1 (the gate open) it rewards
    like the attended object's own.

    Parameters
    ----------
    enabled : bool
        True (the thesis): the pathway observes with the gain field (``observe(gate=True)``).
        False (the ablation): every site at gain 1.
    """

    def __init__(self, enabled: bool = True):
        if not isinstance(enabled, (bool, np.bool_)):
            raise ParameterError("AttentionGate.enabled", enabled, "True or False")
        self.enabled = bool(enabled)

    def passed(self, recognition: Recognition, effect: str | None = None) -> list:
        """The reports (of kind ``effect`` if given) that PF made: the events whose gated
        drive crossed PF's threshold."""
        if not isinstance(recognition, Recognition):
            raise ParameterError("AttentionGate.reward.recognition", recognition, "a Recognition")
        if effect is not None and effect not in RECOGNISED_KINDS:
            raise ParameterError("AttentionGate.reward.effect", effect, f"None or one of {RECOGNISED_KINDS}")
        if recognition.gate != self.enabled:
            raise ParameterError("AttentionGate.reward.recognition", f"observed with gate={recognition.gate}",
                                 f"an observation with gate={self.enabled} (this gate's)")
        return [r for r in recognition.reports if effect is None or r["kind"] == effect]

    def reward(self, recognition: Recognition, effect: str | None = None) -> float:
        """Recognition reward in [0, 1]: the peak of PF's response to ``effect`` (any kind
        if None) over its response to a full attended event; 0 if PF did not report it."""
        best = max([float(r["strength"]) for r in self.passed(recognition, effect)], default=0.0)
        return float(np.clip(best, 0.0, 1.0))
