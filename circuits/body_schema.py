"""The body schema: a forward model of the arm learned from watching the hand (thesis §3.3,
§4.3.1; the posterior parietal / cerebellar forward model).

F5's plans are object-centred: a perturbation is "a small change to the location that the
model perceives the object to be in" (§4.3.1), a waypoint a point near the perceived object
(§7.3.1). To turn such a point into a goal motor state the agent needs to know where its hand
goes for a posture. It is not told: while it babbles (stage 1), the eye sees the palm on the
retina and proprioception reports the joint angles, and `BodySchema` learns the map

.. math:: \\hat h(q) = W_0 + \\sum_{s, k} W_{sk} \\cos(\\theta_s(q) - \\varphi_k)

from those pairs: each arm segment ``s`` has a population of ``units`` cosine-tuned neurons
(preferred directions ``phi_k`` evenly around the circle, as the direction tuning of motor
and parietal cortex) coding its orientation in the body frame, ``theta_upper = q1`` and
``theta_fore = q1 + q2`` (proprioception of the joint angles, summed along the chain), read
out linearly into retinal coordinates. What is innate is the form: the arm is a chain of
rigid segments seen in the plane. What is learned is everything the world sets: the
segments' lengths, where the eye sits and how large it sees the arm. The weights are the least-squares fit of everything seen so far (the fixed
point of the delta rule :math:`\\Delta W = \\eta (h - \\hat h)\\phi^T`, computed from its
sufficient statistics, so the result does not depend on a learning rate or on the order of
the samples).

Its inverse on one arm branch (`BodySchema.inverse`) is a damped Gauss-Newton descent on the
learned model from a posture on that branch; the hand's axes (`BodySchema.hand_axis`) come
from the model's own Jacobian: moving the elbow moves the palm across the forearm. Positions
are in retinal units ([-1, 1] over the visual field); no link length, camera calibration or
object size enters.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive

__all__ = ["BodySchemaParams", "BodySchema", "UntrainedBodySchema"]


class UntrainedBodySchema(RuntimeError):
    """The body schema was asked for a position before it saw its hand (stage 1 not run)."""


@dataclass(frozen=True)
class BodySchemaParams:
    """How the body schema codes joint space and fits what it sees.

    units : int, cosine-tuned neurons per arm segment (preferred directions evenly spaced).
    ridge : float, the prior that keeps the readout weights small (a weight decay).
    min_samples : int, views of the hand before the schema answers.
    tolerance : retinal units, the residual below which an inverse is a solution.
    iterations : int, Gauss-Newton steps of an inverse.
    edge : float, views with the palm this close to the edge of the visual field (|u| or
        |v| above ``edge``) are not used: a palm partly out of view has its centroid pulled
        inward.
    """

    units: int = 8
    ridge: float = 1e-6
    min_samples: int = 20
    tolerance: float = 0.004
    iterations: int = 30
    edge: float = 0.93

    def __post_init__(self):
        check_int("BodySchemaParams.units", self.units, low=3)
        check_positive("BodySchemaParams.ridge", self.ridge)
        check_int("BodySchemaParams.min_samples", self.min_samples, low=1)
        check_positive("BodySchemaParams.tolerance", self.tolerance)
        check_int("BodySchemaParams.iterations", self.iterations, low=1)
        check_positive("BodySchemaParams.edge", self.edge)


class BodySchema:
    """Joint angles -> where the palm appears on the retina, learned from babbling.

    Parameters
    ----------
    joint_limits : (2, 2) array, rad
        The span of the joint-space code (proprioception's range).
    params : BodySchemaParams

    Attributes
    ----------
    gram, moment : the fit's sufficient statistics (sum of phi phi^T and of phi h^T)
    samples : int, views of the hand so far (the bias unit's entry of ``gram``)
    """

    _state = ("gram", "moment")   # persisted by neurocausal.agentfile

    area = "PPC"

    def __init__(self, joint_limits, params: BodySchemaParams | None = None):
        self.params = p = params or BodySchemaParams()
        lim = np.asarray(joint_limits, dtype=float)
        if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
            raise ParameterError("BodySchema.joint_limits", joint_limits, "a (2, 2) array of (low, high) rows")
        self.joint_limits = lim
        self.preferred = 2 * np.pi * np.arange(p.units) / p.units
        n = 1 + 2 * p.units
        self.gram = np.zeros((n, n))
        self.moment = np.zeros((n, 2))
        self._w, self._w_key = None, None

    # -- learning ---------------------------------------------------------------------------
    def features(self, q) -> np.ndarray:
        """The segment-orientation code of postures ``q`` ((2,) or (m, 2)): a bias unit, then
        the cosine-tuned units of the upper arm and of the forearm, (m, 1 + 2 units)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        theta = np.stack([q[:, 0], q[:, 0] + q[:, 1]], axis=1)          # segment orientations
        a = np.cos(theta[:, :, None] - self.preferred[None, None, :]).reshape(len(q), -1)
        return np.hstack([np.ones((len(q), 1)), a])

    def observe(self, q, hand) -> int:
        """Add views: postures ``q`` (m, 2) rad with the palm seen at ``hand`` (m, 2) retinal
        units; rows with a NaN (the hand out of view) or at the edge of the field are
        skipped. Returns the rows used."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        h = np.atleast_2d(np.asarray(hand, dtype=float))
        if q.shape[1:] != (2,) or h.shape != q.shape:
            raise ParameterError("BodySchema.observe", (q.shape, h.shape), "matching (m, 2) posture and hand arrays")
        ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(h), axis=1)
        ok &= np.all(np.abs(np.nan_to_num(h, nan=np.inf)) <= self.params.edge, axis=1)
        if not ok.any():
            return 0
        phi = self.features(q[ok])
        self.gram += phi.T @ phi
        self.moment += phi.T @ h[ok]
        return int(ok.sum())

    def load_state(self, other: "BodySchema") -> None:
        """Take over what ``other`` has learned (a copy: the two learn apart from here)."""
        if other.gram.shape != self.gram.shape:
            raise ParameterError("BodySchema.load_state", other.params.units, f"a schema of {self.params.units} units")
        self.gram[...], self.moment[...] = other.gram, other.moment

    @property
    def samples(self) -> int:
        return int(round(self.gram[0, 0]))   # the bias unit is 1 in every view

    @property
    def trained(self) -> bool:
        return self.samples >= self.params.min_samples

    def _weights(self) -> np.ndarray:
        if not self.trained:
            raise UntrainedBodySchema(
                f"the body schema has seen its hand {self.samples} times (it needs {self.params.min_samples}): "
                "train stage 1 (reach-to-touch) first, the agent learns its body while it babbles")
        key = (float(self.gram[0, 0]), float(self.moment.sum()), float(self.gram.sum()))
        if self._w is None or key != self._w_key:   # the statistics changed (new views, a load)
            n = self.gram.shape[0]
            self._w = np.linalg.solve(self.gram + self.params.ridge * np.eye(n), self.moment)
            self._w_key = key
        return self._w

    # -- the model --------------------------------------------------------------------------
    def forward(self, q) -> np.ndarray:
        """Where the palm appears for posture ``q`` (2,), retinal units (2,)."""
        return (self.features(q) @ self._weights())[0]

    def jacobian(self, q, eps: float = 1e-3) -> np.ndarray:
        """d forward / d q at ``q``, (2, 2) (central differences of the learned model)."""
        q = np.asarray(q, dtype=float)
        pts = np.array([q + [eps, 0], q - [eps, 0], q + [0, eps], q - [0, eps]])
        f = self.features(pts) @ self._weights()
        return np.column_stack([(f[0] - f[1]) / (2 * eps), (f[2] - f[3]) / (2 * eps)])

    def hand_axis(self, q) -> np.ndarray:
        """Unit vector along the forearm at ``q`` (retinal frame): moving the elbow alone moves
        the palm across the forearm, so the forearm is that direction turned by -90 deg."""
        j = self.jacobian(q)[:, 1]
        n = float(np.hypot(*j))
        if n == 0.0:
            return np.array([1.0, 0.0])
        return np.array([j[1], -j[0]]) / n

    def inverse(self, xy, start, elbow_sign: float | None = None):
        """A posture that puts the palm at ``xy`` (retinal units), found by damped
        Gauss-Newton on the learned model from ``start`` (rad), on the branch of
        ``elbow_sign`` (default: that of ``start``); None when the residual stays above
        ``tolerance`` (out of reach)."""
        p, lim = self.params, self.joint_limits
        target = np.asarray(xy, dtype=float)
        q = np.clip(np.asarray(start, dtype=float).copy(), lim[:, 0], lim[:, 1])
        sign = (1.0 if q[1] >= 0 else -1.0) if elbow_sign is None else (1.0 if elbow_sign >= 0 else -1.0)
        floor = 0.02   # rad: the branch's edge (the straight arm is on neither)
        q[1] = sign * max(abs(q[1]), floor) if q[1] * sign <= 0 else q[1]
        lam = 1e-3
        err = target - self.forward(q)
        for _ in range(p.iterations):
            if float(np.hypot(*err)) < p.tolerance * 0.25:
                break
            J = self.jacobian(q)
            step = np.linalg.solve(J.T @ J + lam * np.eye(2), J.T @ err)
            step = step * min(1.0, 0.5 / max(float(np.abs(step).max()), 1e-12))   # at most 0.5 rad a step
            qn = np.clip(q + step, lim[:, 0], lim[:, 1])
            qn[1] = sign * max(sign * qn[1], floor)
            en = target - self.forward(qn)
            if np.hypot(*en) < np.hypot(*err):
                q, err, lam = qn, en, max(lam * 0.3, 1e-6)
            else:
                lam *= 10.0
        return q if float(np.hypot(*err)) < p.tolerance else None

    def other_branch(self, q, guesses: int = 9):
        """The posture on the other arm branch that puts the palm where ``q`` does (None if
        none is found): `inverse` from shoulder angles spread over the joint range."""
        q = np.asarray(q, dtype=float)
        target = self.forward(q)
        sign = -1.0 if q[1] >= 0 else 1.0
        best, best_err = None, np.inf
        for s in np.linspace(self.joint_limits[0, 0], self.joint_limits[0, 1], guesses):
            sol = self.inverse(target, np.array([s, sign * abs(q[1])]), sign)
            if sol is not None:
                e = float(np.hypot(*(self.forward(sol) - target)))
                if e < best_err:
                    best, best_err = sol, e
        return best

    def info(self) -> dict:
        return {"neurons": int(self.gram.shape[0]), "samples": int(self.samples), "trained": bool(self.trained)}
