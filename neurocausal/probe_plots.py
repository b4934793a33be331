"""Plots of a `neurocausal.probe.Probe`: what each area did in one attempt (thesis §7.4,
CONVENTIONS 9: plots read probe data only).

- `plot_raster`: spike raster per spiking area, with the episode's phases;
- `plot_rates`: population rates, F1's setpoint, VTA's dopamine and expectation, LF windows;
- `plot_recognition`: the STS -> PF -> F5m pools, their reports and the LF windows (§5.1.2);
- `plot_snapshot`: F2/F4 spike counts of the planning window over the joint grid (fig 4.9);
- `plot_wiring`: the wiring of `Brain.projections()` (figs 4.1a, 5.1);
- `plot_learning`: c, d and w of the sampled plastic synapses of a learning attempt.

Each returns a matplotlib ``Figure`` (no pyplot, no global state) and, given ``path``,
writes it atomically. `neurocausal.probe` re-exports them; matplotlib is imported only here.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError
from .io import atomic_savefig

if TYPE_CHECKING:
    from .probe import Probe

__all__ = ["plot_raster", "plot_rates", "plot_recognition", "plot_snapshot", "plot_wiring", "plot_learning"]


def _figure(**kw):
    from matplotlib.figure import Figure   # no pyplot: no global state, no GUI backend

    return Figure(**kw)


def _finish(fig, path):
    if path is not None:
        atomic_savefig(fig, path, dpi=110, bbox_inches="tight")
    return fig


# The retina's grid spans [-1, 1]^2 in normalised image coordinates (circuits/retina.py,
# `Retina.code`); the probe stores its size only, so a square V1 is read as that grid.
_RETINA_RANGE = (-1.0, 1.0)
_LABEL_PT = 7   # phase-label font size, points


def _time_range(probe: Probe) -> tuple:
    """The one time axis of every probe panel: the probe's bins (planning window to the end
    of the episode), s."""
    return float(probe.bins[0]), float(probe.bins[-1])


def _phase_markers(ax, probe: Probe, labels: bool = False):
    """Shade the phases with a duration, dash the instants, draw movement onset (t = 0);
    with ``labels``, name the phases in a strip above ``ax`` (`_phase_labels`)."""
    from .probe import _PHASE_COLOURS

    for p in probe.phases:
        c = _PHASE_COLOURS.get(p["name"], "k")
        if p["t_end"] > p["t_start"]:
            ax.axvspan(p["t_start"], p["t_end"], color=c, alpha=0.08, lw=0)
        else:
            ax.axvline(p["t_start"], color=c, ls="--", lw=1)
    ax.axvline(0.0, color="k", lw=0.8)
    if labels:
        _phase_labels(ax, probe)


def _phase_levels(starts, widths) -> list:
    """Greedy rows for labels that start at ``starts`` and are ``widths`` long (same units):
    each label goes to the lowest row whose last label ended before it starts."""
    ends, out = [], []
    for s, w in zip(starts, widths):
        for k, e in enumerate(ends):
            if s > e:
                ends[k] = s + w
                out.append(k)
                break
        else:
            ends.append(s + w)
            out.append(len(ends) - 1)
    return out


def _phase_labels(ax, probe: Probe) -> int:
    """Phase names above ``ax``, horizontal, each at its start time, stacked in rows so that
    none overlaps another (phases that start together, such as ``perceive`` and
    ``plan_reach`` at the start of the planning window, get a row each). Needs the x limits
    set. Returns the number of rows."""
    from matplotlib.transforms import blended_transform_factory

    from .probe import _PHASE_COLOURS

    lo, hi = ax.get_xlim()
    fig = ax.get_figure()
    w_in = fig.get_figwidth() * ax.get_position().width
    h_in = fig.get_figheight() * ax.get_position().height
    per_char = (hi - lo) * (0.62 * _LABEL_PT / 72.0) / max(w_in, 1e-3)   # data units per character
    seen, items = set(), []
    for p in sorted(probe.phases, key=lambda p: p["t_start"]):
        key = (p["name"], round(p["t_start"], 4))
        if key in seen or not lo <= p["t_start"] <= hi:
            continue
        seen.add(key)
        items.append(p)
    levels = _phase_levels([p["t_start"] for p in items], [(len(p["name"]) + 1) * per_char for p in items])
    row = (1.35 * _LABEL_PT / 72.0) / max(h_in, 1e-3)   # one row, in axes fractions
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    for p, k in zip(items, levels):
        c = _PHASE_COLOURS.get(p["name"], "k")
        ax.text(p["t_start"], 1.02 + k * row, p["name"], transform=tr, fontsize=_LABEL_PT, color=c,
                ha="left", va="bottom", clip_on=False)
    return max(levels, default=-1) + 1


def _legend_outside(ax, **kw):
    """A legend to the right of the axes (never over the data or the phase labels)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False, **kw)


def _grid_of(probe: Probe, area: str):
    """``(shape, low, high, axis names, unit)`` of the grid an area's neurons tile (neuron
    ``k = i * n1 + j`` prefers ``(g0_i, g1_j)``, `neurocausal.population.GridCode`), or None."""
    n = probe.n_neurons.get(area, 0)
    if area == "F2/F4" and probe.grid_shape and int(np.prod(probe.grid_shape)) == n:
        return (tuple(probe.grid_shape), np.asarray(probe.grid_low, float), np.asarray(probe.grid_high, float),
                ("shoulder", "elbow"), "rad")
    if area == "V1":
        m = int(round(np.sqrt(n)))
        if m >= 2 and m * m == n:
            return ((m, m), np.full(2, _RETINA_RANGE[0]), np.full(2, _RETINA_RANGE[1]), ("retinal x", "retinal y"),
                    "image units")
    return None


def _receptive_y(idx, grid):
    """Neuron indices -> y of a raster ordered by preferred value: neuron ``(i, j)`` is drawn
    at ``g0_i + spacing0 * (j / n1 - 1/2)``, i.e. rows by the first preferred coordinate
    (at their true value), the second coordinate increasing within each row."""
    (n0, n1), lo, hi, _, _ = grid
    sp0 = (hi[0] - lo[0]) / (n0 - 1)
    i, j = np.divmod(np.asarray(idx, np.int64), n1)
    return lo[0] + sp0 * i + sp0 * (j / n1 - 0.5)


def _raster_marks(ax, probe: Probe, area: str, grid) -> None:
    """The value the area's activity should sit at: the decoded goal's shoulder for F2/F4,
    the attended centroid's x for V1."""
    if area == "F2/F4" and np.all(np.isfinite(probe.goal)):
        ax.axhline(probe.goal[0], color="tab:red", lw=0.8, ls=":")
        ax.text(1.0, probe.goal[0], f" goal\n {probe.goal[0]:.2f}", transform=ax.get_yaxis_transform(),
                fontsize=6, color="tab:red", va="center", ha="left", clip_on=False)
    if area == "V1":
        for p in probe.phases:
            c = (p.get("detail") or {}).get("centroid")
            if p["name"] == "perceive" and c is not None and np.all(np.isfinite(c)):
                ax.axhline(c[0], color="tab:red", lw=0.8, ls=":")
                ax.text(1.0, c[0], f" target\n {c[0]:.2f}", transform=ax.get_yaxis_transform(), fontsize=6,
                        color="tab:red", va="center", ha="left", clip_on=False)
                break


def plot_raster(probe: Probe, path=None, areas=None, t_range=None):
    """Spike raster per spiking area, with the episode's phases (shaded intervals, dashed
    instants, named above the top panel) and movement onset (``t = 0``).

    Neurons are ordered by what they prefer: F2/F4 by preferred posture (rows at their
    preferred shoulder angle, rad, the elbow increasing within a row), V1 by preferred
    retinal position (rows at their retinal x, the y within a row); the decoded goal and the
    attended target are marked. Other areas (the inhibitory pool) keep their indices. Each
    panel gives its spike count ("0 spikes" on a silent pool). ``t_range`` defaults to the
    probe's whole time axis, the one `plot_rates` uses.
    """
    areas = list(areas or probe.spikes)
    if not areas:
        raise ParameterError("plot_raster.areas", areas, "a probe with spike trains (a spiking realisation)")
    fig = _figure(figsize=(7.5, 1.8 + 1.6 * len(areas)), layout="constrained")
    axs = fig.subplots(len(areas), 1, sharex=True, squeeze=False)[:, 0]
    t_range = tuple(t_range) if t_range is not None else _time_range(probe)
    for ax, a in zip(axs, areas):
        i, t = probe.spikes[a]
        grid = _grid_of(probe, a)
        n = probe.n_neurons[a]
        if grid is not None:
            (n0, _), lo, hi, names, unit = grid
            sp0 = (hi[0] - lo[0]) / (n0 - 1)
            ax.plot(t, _receptive_y(i, grid), "|", ms=2.5, color="k")
            ax.set_ylim(lo[0] - 0.5 * sp0, hi[0] + 0.5 * sp0)
            ax.set_ylabel(f"{a}: preferred\n{names[0]} ({unit})", fontsize=8)
            _raster_marks(ax, probe, a, grid)
        else:
            ax.plot(t, i, "|", ms=2.5, color="k")
            ax.set_ylim(-0.5, n - 0.5)
            ax.set_ylabel(f"{a}\nneuron index", fontsize=8)
        inside = int(np.sum((t >= t_range[0]) & (t <= t_range[1])))
        ax.text(0.99, 0.95, f"{inside} spikes" if inside else "0 spikes (silent)", transform=ax.transAxes,
                ha="right", va="top", fontsize=7, color="0.2" if inside else "tab:red",
                bbox=dict(fc="white", ec="none", alpha=0.8, pad=1))
        _phase_markers(ax, probe)
    axs[-1].set_xlim(*t_range)
    _phase_labels(axs[0], probe)
    axs[-1].set_xlabel("episode time (s); movement onset at 0")
    order = [f"{a}: {_grid_of(probe, a)[3][1]} within each row" for a in areas if _grid_of(probe, a) is not None]
    fig.suptitle(f"{probe.meta.get('target')}: {probe.meta.get('outcome')} "
                 f"({probe.meta.get('codegen') or probe.meta.get('backend')})"
                 + (f"\nneurons ordered by preference ({'; '.join(order)})" if order else ""), fontsize=9)
    return _finish(fig, path)


def _dopamine_events(probe: Probe) -> list:
    """``(t, dopamine, expectation, reward)`` of each dopamine release: the ``dopamine``
    phases of VTA, with the touch score of the ``touch`` phase at that time as the reward
    (None if there is none)."""
    touches = {round(p["t_start"], 6): (p.get("detail") or {}).get("score") for p in probe.phases if p["name"] == "touch"}
    out = []
    for p in probe.phases:
        if p["name"] == "dopamine" and p.get("area", "VTA") == "VTA":
            d = p.get("detail") or {}
            out.append((float(p["t_start"]), float(d.get("dopamine", np.nan)), float(d.get("expectation", np.nan)),
                        touches.get(round(p["t_start"], 6))))
    return out


def _plot_vta(ax, probe: Probe) -> None:
    """Dopamine as a stem at the time it is released, with the expectation V it was
    computed against (and the touch score r, the reward, when there is one): D = g (r - V)."""
    ev = _dopamine_events(probe)
    if not ev:
        ax.text(0.5, 0.5, "no dopamine released in this attempt (a test trial, learn=False, releases none)",
                transform=ax.transAxes, ha="center", va="center", fontsize=7, color="0.4")
        ax.set_ylim(-0.05, 1.0)
    for k, (t, da, ex, r) in enumerate(ev):
        first = k == 0
        ax.vlines(t, 0, da, color="tab:purple", lw=2)
        ax.plot([t], [da], "o", color="tab:purple", ms=5, label="dopamine D" if first else None)
        ax.plot([t], [ex], "_", color="tab:orange", ms=14, mew=2, label="expectation V" if first else None)
        if r is not None:
            ax.plot([t], [r], "v", color="tab:red", ms=5, label="reward r (touch score)" if first else None)
        txt = f"D = {da:.2f}" + (f" (r {r:.2f} - V {ex:.2f})" if r is not None else f" (V {ex:.2f})")
        ax.annotate(txt, (t, da), xytext=(-4, 2), textcoords="offset points", ha="right", va="bottom", fontsize=7,
                    color="tab:purple")
    if ev:
        vals = [v for e in ev for v in e[1:] if v is not None and np.isfinite(v)]
        ax.set_ylim(min(0.0, min(vals)) - 0.05, max(vals) * 1.35 + 0.05)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_ylabel("VTA\n(reward units)", fontsize=8)


def plot_rates(probe: Probe, path=None):
    """Population rates of the spiking areas and the rate-level signals of F1 and VTA over
    the whole episode, with phase markers and the LF nodes' windows of a success.

    One time axis for every panel (the probe's, as `plot_raster`); phase names above the
    top panel; legends beside the panels. VTA's dopamine is drawn as a stem at the time it
    is released, with the expectation and the reward it was computed from.
    """
    fig = _figure(figsize=(8.5, 7.5), layout="constrained")
    nodes = [n for n in probe.lf_nodes if n["window"] is not None]
    ax_r, ax_f1, ax_da, ax_lf = fig.subplots(4, 1, sharex=True,
                                             gridspec_kw={"height_ratios": [3, 2, 2, max(1.5, 0.35 * len(nodes))]})
    x = probe.centres
    for a, r in probe.rates.items():
        ax_r.step(x, r, where="mid", label=a)
    ax_r.set_ylabel("rate\n(Hz per neuron)", fontsize=8)
    _legend_outside(ax_r)
    for s in ("F1.setpoint_shoulder", "F1.setpoint_elbow"):
        if s in probe.signals:
            ax_f1.step(x, probe.signals[s], where="mid", label=s.split(".", 1)[1].replace("_", " "))
    ax_f1.set_ylabel("F1 setpoint\n(rad)", fontsize=8)
    _legend_outside(ax_f1)
    _plot_vta(ax_da, probe)
    _legend_outside(ax_da)
    _plot_lf_windows(ax_lf, probe)
    ax_lf.set_ylabel("LF nodes" if nodes else "LF (no success)", fontsize=8)
    ax_lf.set_xlim(*_time_range(probe))
    for k, ax in enumerate((ax_r, ax_f1, ax_da, ax_lf)):
        _phase_markers(ax, probe, labels=(k == 0))
    ax_lf.set_xlabel("episode time (s); movement onset at 0")
    fig.suptitle(f"{probe.meta.get('target')}: {probe.meta.get('outcome')}"
                 + (f" \u2014 \u201c{probe.meta['sentence']}\u201d" if probe.meta.get("sentence") else ""), fontsize=9)
    return _finish(fig, path)


def _plot_lf_windows(ax, probe: Probe) -> list:
    """One bar per LF node with a time window (thesis §6.2), named on the y axis by its
    category and head (top node first); returns those nodes."""
    nodes = [n for n in probe.lf_nodes if n["window"] is not None]
    k_top = len(nodes) - 1
    for k, n in enumerate(nodes):
        w0, w1 = n["window"]
        ax.plot([w0, max(w1, w0 + 1e-3)], [k_top - k] * 2, lw=4, solid_capstyle="butt")
    ax.set_yticks([k_top - k for k in range(len(nodes))],
                  [f"{n['category']} {n['head']}" + (f" ({n['role']})" if n["category"] == "DP" and n.get("role") else "")
                   for n in nodes], fontsize=6)
    ax.set_ylim(-0.7, max(k_top, 0) + 0.7)
    return nodes


def plot_recognition(probe: Probe, path=None, min_rate: float = 0.5):
    """The recognition pathway over the episode (thesis §5.1.2, §7.4): per area (STS, PF,
    F5m) the rates of the pools that were active (peak over ``min_rate`` Hz), its reports
    (onset markers, attended in colour), the episode's phases and the LF nodes' windows."""
    areas = probe.recognition_areas
    if not areas:
        raise ParameterError("plot_recognition.probe", "no recognition areas", "a probe made with a recognition pathway")
    fig = _figure(figsize=(8.5, 2.0 * len(areas) + 2.4), layout="constrained")
    axs = fig.subplots(len(areas) + 1, 1, sharex=True, squeeze=False,
                       gridspec_kw={"height_ratios": [3] * len(areas) + [2]})[:, 0]
    axs[-1].set_xlim(*_time_range(probe))
    x = probe.centres
    reports = (probe.meta.get("recognition") or {}).get("reports", [])
    for k, (ax, a) in enumerate(zip(axs, areas)):
        shown = 0
        for name, sig in probe.signals.items():
            if name.startswith(a + ".") and np.nanmax(sig) > min_rate:
                ax.plot(x, sig, lw=1, label=name.split(".", 1)[1])
                shown += 1
        if not shown:
            ax.text(0.5, 0.5, "silent", transform=ax.transAxes, ha="center", color="0.5")
        for rep in reports:
            t = rep["onset"] if a != "F5m" else rep.get("f5m_onset")
            if t is not None and a != "STS":
                ax.axvline(t, color="tab:red" if rep["attended"] else "0.6", lw=0.8, ls=":")
        ax.set_ylabel(f"{a}\n(Hz per neuron)", fontsize=8)
        _legend_outside(ax)
        _phase_markers(ax, probe, labels=(k == 0))
    ax_lf = axs[-1]
    _plot_lf_windows(ax_lf, probe)
    ax_lf.set_ylabel("LF nodes")
    _phase_markers(ax_lf, probe)
    ax_lf.set_xlabel("episode time (s); movement onset at 0")
    fig.suptitle(f"{probe.meta.get('target')}: \u201c{probe.meta.get('sentence')}\u201d "
                 f"(recognition: {(probe.meta.get('recognition') or {}).get('backend')})", fontsize=9)
    return _finish(fig, path)


def plot_snapshot(probe: Probe, path=None):
    """F2/F4 spike counts of the planning window over the joint grid, with the WTA winner,
    its readout neighbourhood and the decoded goal (thesis fig 4.9 style)."""
    if not probe.grid_shape:
        raise ParameterError("plot_snapshot.probe", "no F2/F4 window", "a probe with a recorded F2/F4 planning window")
    counts = probe.counts.reshape(probe.grid_shape)
    lo, hi = probe.grid_low, probe.grid_high
    fig = _figure(figsize=(5.5, 4.5))
    ax = fig.subplots()
    im = ax.imshow(counts.T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), aspect="auto", cmap="viridis",
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label="spikes in the planning window")
    if counts.max() > 0:
        w = np.unravel_index(int(np.argmax(counts)), counts.shape)
        sp = (hi - lo) / (np.array(probe.grid_shape) - 1)
        r = probe.meta.get("radius", 1)
        c = lo + sp * np.array(w)
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle(c - sp * (r + 0.5), *(sp * (2 * r + 1)), fill=False, ec="w", lw=1, ls="--",
                               label="WTA winner's neighbourhood"))
    if np.all(np.isfinite(probe.goal)):
        ax.plot(*probe.goal, "r+", ms=14, mew=2, label="decoded goal (WTA-local)")
    if np.all(np.isfinite(probe.executed_goal)):
        ax.plot(*probe.executed_goal, "wx", ms=8, label="executed goal")
    ax.set_xlabel("shoulder (rad)")
    ax.set_ylabel("elbow (rad)")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("F2/F4 population snapshot")
    return _finish(fig, path)


_LAYOUT = {"retina": (0, 2), "V1": (1, 2), "F2/F4": (2, 2), "F1": (3, 2), "spinal PID": (4, 2),
           "proprioception": (2, 3.2), "touch": (1, 0.2), "VTA": (2, 0.8), "F5": (3, 3.2), "grasp": (3, 0.2),
           # stage 3 (thesis fig 5.1): selection along the top, recognition on the right
           "dlPFC": (4.4, 3.2), "AIP": (5.6, 3.2), "cIPS": (6.8, 3.2), "mPFC": (4.6, 1.1),
           "attention": (5.8, 1.7), "PF": (5.8, 0.6), "STS": (7.0, 0.6), "events": (7.0, -0.15),
           "F5m": (7.0, 1.7)}


def plot_wiring(brain_or_projections=None, path=None):
    """The wiring diagram: areas as nodes, `Projection` s as edges (thesis fig 4.1a, 5.1).

    Solid: excitatory; dashed: modulatory (dopamine); dotted: efference copy / teaching.
    Plastic projections are drawn thick and red and labelled "plastic". Pass a `Brain` (its
    stage-2 F5 projections are left out until ``add_f5()`` built F5), a list of
    projections, or nothing (every projection of `Brain.projections()`).
    """
    from neurocausal.circuits.brain import Brain

    if brain_or_projections is None:
        projs = Brain.projections()
    elif isinstance(brain_or_projections, Brain):
        projs = brain_or_projections.projections()
        if brain_or_projections.f5 is None:
            projs = [p for p in projs if "F5" not in (p.source, p.target) and p.source != "grasp"]
    else:
        projs = list(brain_or_projections)
    names = []
    for p in projs:
        for n in (p.source, p.target):
            if n not in names:
                names.append(n)
    pos = {}
    extra = [n for n in names if n not in _LAYOUT]
    for k, n in enumerate(extra):
        pos[n] = (5 + 0.8 * np.cos(2 * np.pi * k / max(len(extra), 1)), 2 + 0.8 * np.sin(2 * np.pi * k / max(len(extra), 1)))
    pos.update({n: _LAYOUT[n] for n in names if n in _LAYOUT})
    fig = _figure(figsize=(9, 5))
    ax = fig.subplots()
    style = {"excitatory": "-", "modulatory": "--", "efference": ":"}
    for p in projs:
        (x0, y0), (x1, y1) = pos[p.source], pos[p.target]
        col, lw = ("tab:red", 2.5) if p.plastic else ("0.3", 1.2)
        if p.source == p.target:
            ax.annotate("", xy=(x0 + 0.15, y0 + 0.2), xytext=(x0 - 0.15, y0 + 0.2),
                        arrowprops=dict(arrowstyle="->", color=col, lw=lw, ls=style.get(p.kind, "-"),
                                        connectionstyle="arc3,rad=-1.5"))
            xm, ym = x0 + 0.45, y0 + 0.25   # beside the loop, clear of the title
        else:
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                        arrowprops=dict(arrowstyle="-|>", color=col, lw=lw, ls=style.get(p.kind, "-"),
                                        shrinkA=22, shrinkB=22, connectionstyle="arc3,rad=0.12"))
            xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
        if p.plastic:
            ax.text(xm, ym + 0.07, "plastic", color="tab:red", fontsize=7, ha="center", va="bottom", clip_on=False)
    for n, (x, y) in pos.items():
        area = not n.islower() or n == "spinal PID"
        ax.text(x, y, n, ha="center", va="center", fontsize=9, clip_on=False,
                bbox=dict(boxstyle="round", fc="lightyellow" if area else "white", ec="k" if area else "0.6"))
    ax.set_xlim(-0.6, max(x for x, _ in pos.values()) + 0.6)
    ax.set_ylim(min(y for _, y in pos.values()) - 0.4, max(y for _, y in pos.values()) + 0.75)
    ax.axis("off")
    ax.set_title("wiring (solid excitatory, dashed dopamine, dotted efference; red = plastic)", fontsize=9)
    return _finish(fig, path)


def plot_learning(probe: Probe, path=None, max_synapses: int = 10):
    """The learning of one attempt (issue 19, item 6): eligibility c, dopamine d and weight
    w of the sampled V1 -> F2/F4 synapses against episode time (Izhikevich 2007, fig 1 style).

    The synapses with the largest :math:`|\\Delta w|` are drawn in colour (at most
    ``max_synapses`` of them), the fixed random sample in grey; the touch (red) and every
    dopamine release (purple) are marked, and the ops of the plasticity (network runs shaded,
    the silences of `SpikingMap.elapse` not) on every panel. The title gives the attempt's
    weight change over all synapses (`Probe.learning` ``summary``).

    Raises `ParameterError` for a probe without a learning record (an attempt that did not
    learn by R-STDP in spikes).
    """
    L = probe.learning
    if L is None:
        raise ParameterError("plot_learning.probe", "a probe without learning",
                             "a probe of a learning attempt with R-STDP (probe_attempt(..., learn=True))")
    fig = _figure(figsize=(8.5, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = np.asarray(L["t"], float)
    top = np.flatnonzero(L["is_top"])[:max_synapses]
    rnd = np.flatnonzero(L["is_random"] & ~L["is_top"])
    labels = {"c": "eligibility c", "d": "dopamine d", "w": "weight w"}
    for ax, key in zip(axes, ("c", "d", "w")):
        x = np.asarray(L[key], float)
        for k, s in enumerate(rnd):
            ax.plot(t, x[s], color="0.7", lw=0.6, label="random sample" if k == 0 else None)
        for s in top:
            ax.plot(t, x[s], lw=1.0, label=f"{L['pre'][s]}\u2192{L['post'][s]} (\u0394w {L['dw'][s]:+.3g})"
                    if key == "w" else None)
        ax.set_ylabel(labels[key], fontsize=8)
        for o in L["ops"]:
            if o["kind"] == "run":
                ax.axvspan(o["t_start"], o["t_end"], color="tab:blue", alpha=0.07, lw=0)
            elif o["kind"] in ("release", "dopamine"):
                ax.axvline(o["t_start"], color="tab:purple", ls="--", lw=1)
        for p in probe.phases:
            if p["name"] == "touch":
                ax.axvline(p["t_start"], color="tab:red", lw=1)
        ax.axvline(0.0, color="k", lw=0.8)
    _legend_outside(axes[2], title="largest |\u0394w| (pre\u2192post)", title_fontsize=6)
    _legend_outside(axes[0])
    axes[2].set_xlabel("episode time (s); movement onset at 0; red: touch; purple dashed: dopamine; "
                       "blue: network runs", fontsize=8)
    sm = L["summary"]
    fig.suptitle(f"{L['meta']['area']} R-STDP, {probe.meta.get('target')}: {probe.meta.get('outcome')} \u2014 "
                 f"\u03a3|\u0394w| {sm['total_abs_dw']:.3g}, max |\u0394w| {sm['max_abs_dw']:.3g}, "
                 f"{sm['n_changed']} of {sm['n_synapses']} synapses changed", fontsize=9)
    return _finish(fig, path)
