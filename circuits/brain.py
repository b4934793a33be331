"""The whole wiring: areas, projections, and the realisation that runs them
(thesis fig 4.1; brain areas from §2.2.1, figs 2.8-2.9).

Stage 1 (reach-to-touch, §4.2): V1 -> F2/F4 -> F1 -> spinal PID, with VTA dopamine gating
the plasticity of V1 -> F2/F4. Later stages add F5 (perturbation and causative maps), AIP,
dlPFC and the recognition pathway to the same description (stage 3, §5.1: `add_recognition`,
`add_selection`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from neurocausal.errors import ParameterError
from neurocausal.seeding import SeedTree

from .body_schema import BodySchema, BodySchemaParams
from .dopamine import VTA, VTAParams
from .motor import MotorCortex, MotorParams
from .premotor import PerturbationMap, PerturbationMapParams, ReachMap, ReachMapParams
from .retina import Retina, RetinaParams

BACKENDS = ("spiking", "rate")


@dataclass(frozen=True)
class Projection:
    """An edge of the wiring diagram: ``source -> target``; ``plastic`` if it learns;
    ``kind`` is "excitatory", "modulatory" (dopamine) or "efference"."""

    source: str
    target: str
    plastic: bool = False
    kind: str = "excitatory"
    note: str = ""


@dataclass(frozen=True)
class BrainConfig:
    """Parameters of every area, and the realisation (thesis ch. 4)."""

    retina: RetinaParams = field(default_factory=RetinaParams)
    reach: ReachMapParams = field(default_factory=ReachMapParams)
    motor: MotorParams = field(default_factory=MotorParams)
    vta: VTAParams = field(default_factory=VTAParams)
    body_schema: BodySchemaParams = field(default_factory=BodySchemaParams)
    backend: str = "spiking"
    codegen: str = "cython"

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise ParameterError("BrainConfig.backend", self.backend, f"one of {BACKENDS}")
        if self.codegen not in ("cython", "numpy"):
            raise ParameterError("BrainConfig.codegen", self.codegen, "'cython' or 'numpy'")


class Brain:
    """The areas of the model and the realisation of its population maps.

    Parameters
    ----------
    joint_limits : array_like (2, 2)
        The arm's joint limits, rad (the span of the joint-space codes).
    config : BrainConfig
    seeds : SeedTree
        Seeds of the spiking realisation (one stream per map).

    Attributes
    ----------
    v1, f2f4, f1, vta : the areas
    realisation : dict
        Area name -> `RateMap` or `SpikingMap` running that area's population map. Both read
        the same weight arrays, so switching realisation keeps what was learned.
    """
    _state = ("f2f4", "vta", "f5", "body_schema", "realisation")   # persisted by neurocausal.agentfile
    _state_optional = ("realisation", "body_schema")   # body_schema: files before 2026-12-17 have none

    def __init__(self, joint_limits, config: BrainConfig | None = None, seeds: SeedTree | None = None):
        self.config = c = config or BrainConfig()
        self.seeds = seeds or SeedTree(0)
        self.joint_limits = np.asarray(joint_limits, dtype=float)
        self.v1 = Retina(c.retina)
        self.f2f4 = ReachMap(self.v1.code, self.joint_limits, c.reach)
        self.f1 = MotorCortex(c.motor)
        self.vta = VTA(self.v1.code.n, c.vta)
        # the forward model learned from watching the hand (stage 1): F5's frames
        self.body_schema = BodySchema(self.joint_limits, c.body_schema)
        self.f5 = None  # the F5 perturbation map of stage 2, built by add_f5()
        self.recognition = None  # stage 3: STS -> PF -> F5m, built by add_recognition()
        self.aip = self.dlpfc = self.mpfc = None  # stage 3: built by add_selection()
        self.realisation = {}
        self._rate = {}
        self.set_backend(c.backend)

    @property
    def areas(self) -> dict:
        a = {"V1": self.v1, "F2/F4": self.f2f4, "F1": self.f1, "VTA": self.vta, "PPC": self.body_schema}
        if self.f5 is not None:
            a["F5"] = self.f5
        if self.recognition is not None:
            a["STS/PF/F5m"] = self.recognition
        for name, area in (("AIP", self.aip), ("dlPFC", self.dlpfc), ("mPFC", self.mpfc)):
            if area is not None:
                a[name] = area
        return a

    def add_recognition(self, object_names=("tube", "squashable", "lever"), params=None, codegen=None):
        """Build the action-recognition pathway STS -> PF -> F5m (stage 3, thesis §5.1.2-5.1.3);
        it runs in the brain's realisation (``set_backend`` switches it too)."""
        from .recognition import ActionRecognition

        self.recognition = ActionRecognition(object_names, params, backend=self.backend, seeds=self.seeds,
                                             codegen=codegen or self.config.codegen)
        return self.recognition

    def add_selection(self, affordances=None, selection=None, rpe=None, backend=None):
        """Build cIPS/AIP affordances, dlPFC plan selection and the mPFC expected effect
        (stage 3, thesis §5.1.3-5.1.4). ``affordances``: `AffordanceParams`; ``selection``:
        `SelectionParams`; ``rpe``: the `RewardPredictionError` of the recognition dopamine
        (default: the VTA's mode); ``backend``: of dlPFC (default: the brain's; ``set_backend``
        switches it too)."""
        from neurocausal.reward import RewardPredictionError

        from .parietal import Affordances
        from .prefrontal import ActionSelection, ExpectedEffect

        self.aip = Affordances(affordances)
        self.dlpfc = ActionSelection(self.aip.plans, selection, rng=self.seeds.rng("dlPFC"),
                                     backend=backend or self.backend, codegen=self.config.codegen)
        rpe = rpe or RewardPredictionError(self.config.vta.mode, self.config.vta.gain)
        self.mpfc = ExpectedEffect(self.aip.cips.n, self.aip.plans, rpe=rpe)
        return self.aip, self.dlpfc, self.mpfc

    def add_f5(self, params: PerturbationMapParams | None = None) -> PerturbationMap:
        """Build the F5 perturbation map (stage 2, thesis §4.3) and its realisations
        (``realisation["F5.0"]``, ``["F5.1"]``: the two serial stages). Idempotent when
        called again without new parameters."""
        if self.f5 is not None and (params is None or params == self.f5.params):
            return self.f5
        self.f5 = PerturbationMap(self.joint_limits, params, body=self.body_schema)
        self.set_backend(self.backend)
        return self.f5

    @staticmethod
    def projections() -> list:
        """The wiring diagram (thesis fig 4.1a)."""
        return [
            Projection("retina", "V1", note="visual routine: attended centroid"),
            Projection("V1", "F2/F4", plastic=True, note="reach map, three-factor outstar"),
            Projection("F2/F4", "F1", note="goal motor state (WTA-local readout)"),
            Projection("F1", "spinal PID", note="setpoint"),
            Projection("proprioception", "F2/F4", kind="efference", note="teaching pattern at touch"),
            Projection("proprioception", "PPC", plastic=True, note="body schema: posture -> the palm seen"),
            Projection("retina", "PPC", kind="efference", note="the palm seen: the body schema's teacher"),
            Projection("touch", "VTA", note="touch score = reward"),
            Projection("V1", "VTA", plastic=True, note="critic: expected reward per context"),
            Projection("VTA", "F2/F4", kind="modulatory", note="dopamine gates plasticity"),
            # stage 2 (thesis §4.3, fig 4.8), present once add_f5() has built F5
            Projection("F2/F4", "F5", note="goal motor state -> perturbation stage 0"),
            Projection("F5", "F5", plastic=True, note="serial stage 1 sees goal x component 0 (conjunctive)"),
            Projection("F5", "F1", note="perturbation of the goal, removed near the object"),
            Projection("grasp", "VTA", note="lift test: stable 1, unstable 0.5"),
            Projection("VTA", "F5", kind="modulatory", note="grasp dopamine gates F5 plasticity"),
            # stage 3 (thesis §5.1, fig 5.1), present once add_recognition() / add_selection() built them
            Projection("events", "STS", note="the world's event detectors (the oracle, §5.1.3)"),
            Projection("STS", "PF", note="event kind, bound to the object by its location"),
            Projection("attention", "PF", kind="modulatory", note="attention gate: gain 1 on the attended object"),
            Projection("PF", "F5m", note="mirror pools: the recognised action"),
            Projection("PF", "VTA", note="recognition reward of the attended object"),
            Projection("cIPS", "AIP", plastic=True, note="shape features -> affordances, three-factor"),
            Projection("AIP", "dlPFC", note="affordance bias of the plan competition"),
            Projection("dlPFC", "dlPFC", note="winner-take-all, the winner holds itself"),
            Projection("dlPFC", "F5", note="the selected plan"),
            Projection("dlPFC", "mPFC", note="the plan's expected effect"),
            Projection("mPFC", "VTA", plastic=True, note="expectation of the recognition reward"),
            Projection("VTA", "AIP", kind="modulatory", note="dopamine gates affordance learning"),
        ]

    def set_backend(self, backend: str, codegen: str | None = None) -> None:
        """Choose the realisation; weights are shared, so learning carries over."""
        if backend not in BACKENDS:
            raise ParameterError("backend", backend, f"one of {BACKENDS}")
        from neurocausal.backends.simulator import simulator

        sim = simulator()
        self.backend = backend
        codegen = codegen or self.config.codegen
        for area in (self.recognition, self.dlpfc):   # every area with a realisation of its own
            if area is not None:
                area.set_backend(backend)
        maps = {"F2/F4": self.f2f4.map}
        if self.f5 is not None:
            maps.update({"F5.0": self.f5.maps[0], "F5.1": self.f5.maps[1]})
        self._rate = {k: sim.build("population_map", m, realisation="rate") for k, m in maps.items()}
        if backend == "rate":
            self.realisation = dict(self._rate)
        else:
            old = self.realisation
            self.realisation = {}
            for k, m in maps.items():
                r = old.get(k)
                # a map's synapses are plastic in the network when it learns by R-STDP
                plastic = self.f2f4.plasticity if k == "F2/F4" else self.f5.plasticity
                if (r is None or getattr(r, "realisation", "") != "spiking" or r.map is not m or r.codegen != codegen
                        or getattr(r, "plasticity", None) is not plastic):
                    kw = {"plasticity": plastic} if plastic is not None else {}
                    r = sim.build("population_map", m, seed=self.seeds.int_seed(k.replace("/", "").replace(".", "_")),
                                  codegen=codegen, **kw)
                self.realisation[k] = r

    def rate_twin(self, area: str):
        """The rate realisation of an area's map (fast evaluation of learning curves)."""
        return self._rate[area]

    def info(self) -> dict:
        """What realisation made a result (recorded with every result)."""
        return {name: r.info() for name, r in self.realisation.items()}
