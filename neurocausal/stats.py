"""Confidence intervals for what the studies report.

Success rates are binomial proportions: the Wilson score interval (good at small n and near
0 or 1, where the normal approximation fails). Means over seeds use Student's t.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError


def wilson_ci(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    Parameters
    ----------
    successes, trials : int
        Counts, ``0 <= successes <= trials``, ``trials >= 1``.
    confidence : float
        Two-sided confidence level in (0, 1).

    Returns
    -------
    (low, high) : tuple of float, within [0, 1].
    """
    from scipy.stats import norm

    if trials < 1:
        raise ParameterError("trials", trials, ">= 1")
    if not 0 <= successes <= trials:
        raise ParameterError("successes", successes, f"in [0, {trials}]")
    z = float(norm.ppf(0.5 + confidence / 2))
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    # at 0 and at n successes the bound is 0 (1) exactly; floats would give 1 - 1e-16
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def mean_ci(values, confidence: float = 0.95, bounds=(None, None)) -> dict:
    """Mean, standard deviation and Student-t confidence interval of a sample.

    Parameters
    ----------
    values : iterable of float
        The sample (e.g. one rate per seed); non-finite values are refused.
    confidence : float
        Two-sided confidence level (default 0.95).
    bounds : (low, high)
        The range the quantity can take (None: unbounded): the interval is clipped to it,
        so a rate's interval stays in [0, 1] and a count's above its least possible value.

    Returns
    -------
    dict
        ``{"mean", "std", "ci_low", "ci_high", "n"}``: the mean, the sample standard
        deviation (ddof 1), :math:`\\bar x \\pm t_{n-1} s / \\sqrt n`, and the size. With one
        value the interval is the value itself (and says so through ``n == 1``).

    Raises
    ------
    neurocausal.errors.ParameterError
        An empty sample or non-finite values.
    """
    from scipy.stats import t

    x = np.asarray(list(values), dtype=float)
    if x.size == 0:
        raise ParameterError("values", [], "a non-empty sequence")
    if not np.all(np.isfinite(x)):
        raise ParameterError("values", x.tolist(), "finite numbers")
    m = float(x.mean())
    if x.size == 1:
        return {"mean": m, "std": 0.0, "ci_low": m, "ci_high": m, "n": 1}
    s = float(x.std(ddof=1))
    h = float(t.ppf(0.5 + confidence / 2, x.size - 1)) * s / math.sqrt(x.size)
    lo, hi = m - h, m + h
    if bounds[0] is not None:
        lo = max(lo, float(bounds[0]))
    if bounds[1] is not None:
        hi = min(hi, float(bounds[1]))
    return {"mean": m, "std": s, "ci_low": lo, "ci_high": hi, "n": int(x.size)}


def pooled_rate(successes, trials, confidence: float = 0.95) -> dict:
    """A success rate over seeds: per-seed rates, their mean with a t-interval, and the Wilson
    interval of the pooled counts (what every study prints beside the thesis's figure).

    Parameters
    ----------
    successes, trials : sequence of int
        Per seed.
    confidence : float
        Two-sided confidence level (default 0.95).

    Returns
    -------
    dict
        `mean_ci` of the per-seed rates (``mean``, ``std``, ``ci_low``, ``ci_high``, ``n``)
        plus ``per_seed``, ``successes``, ``trials`` (pooled) and ``wilson_low``,
        ``wilson_high`` (`wilson_ci` of the pooled counts).
    """
    s = np.asarray(successes, dtype=int)
    n = np.asarray(trials, dtype=int)
    rates = s / n
    out = mean_ci(rates, confidence, bounds=(0.0, 1.0))
    lo, hi = wilson_ci(int(s.sum()), int(n.sum()), confidence)
    out.update({"per_seed": rates.tolist(), "successes": int(s.sum()), "trials": int(n.sum()),
                "wilson_low": lo, "wilson_high": hi})
    return out
