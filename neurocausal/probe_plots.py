"""Plots of a `neurocausal.probe.Probe`: what each area did in one attempt (thesis §7.4,
CONVENTIONS 9: plots read probe data only).

- `plot_raster`: spike raster per spiking area, with the episode's phases;
- `plot_rates`: population rates, F1's setpoint, VTA's dopamine and expectation, LF windows;
- `plot_recognition`: the STS -> PF -> F5m pools, their reports and the LF windows (§5.1.2);
- `plot_snapshot`: F2/F4 spike counts of the planning window over the joint grid (fig 4.9);
- `plot_wiring`: the wiring of `Brain.projections()` (figs 4.1a, 5.1).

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

__all__ = ["plot_raster", "plot_rates", "plot_recognition", "plot_snapshot", "plot_wiring"]


def _figure(**kw):
    from matplotlib.figure import Figure   # no pyplot: no global state, no GUI backend

    return Figure(**kw)


def _finish(fig, path):
    if path is not None:
        atomic_savefig(fig, path, dpi=110, bbox_inches="tight")
    return fig


def _phase_markers(ax, probe: Probe, labels: bool = False):
    from .probe import _PHASE_COLOURS

    for p in probe.phases:
        c = _PHASE_COLOURS.get(p["name"], "k")
        if p["t_end"] > p["t_start"]:
            ax.axvspan(p["t_start"], p["t_end"], color=c, alpha=0.08, lw=0)
        else:
            ax.axvline(p["t_start"], color=c, ls="--", lw=1)
        if labels:
            ax.text(p["t_start"], 1.0, p["name"], transform=ax.get_xaxis_transform(), fontsize=7, color=c,
                    rotation=90, va="top", ha="right", clip_on=True)
    ax.axvline(0.0, color="k", lw=0.8)


def plot_raster(probe: Probe, path=None, areas=None, t_range=None):
    """Spike raster per spiking area, with the episode's phases (shaded intervals, dashed
    instants) and movement onset (``t = 0``). ``t_range`` defaults to the planning window
    (the only time the spiking maps run in stage 1), or to the whole episode when a
    recognition area is drawn."""
    from .probe import RECOGNITION_AREAS

    areas = list(areas or probe.spikes)
    if not areas:
        raise ParameterError("plot_raster.areas", areas, "a probe with spike trains (a spiking realisation)")
    fig = _figure(figsize=(7, 1.6 + 1.5 * len(areas)))
    axs = fig.subplots(len(areas), 1, sharex=True, squeeze=False)[:, 0]
    lo = probe.bins[0]
    if t_range is None and any(a in RECOGNITION_AREAS for a in areas):
        t_range = (lo, probe.bins[-1])
    t_range = t_range or (lo - 0.01, 0.02)
    for k, (ax, a) in enumerate(zip(axs, areas)):
        i, t = probe.spikes[a]
        ax.plot(t, i, "|", ms=2, color="k")
        ax.set_ylim(-0.5, probe.n_neurons[a] - 0.5)
        ax.set_ylabel(f"{a}\nneuron")
        _phase_markers(ax, probe, labels=(k == 0))
    axs[-1].set_xlim(*t_range)
    axs[-1].set_xlabel("episode time (s); movement onset at 0")
    fig.suptitle(f"{probe.meta.get('target')}: {probe.meta.get('outcome')} "
                 f"({probe.meta.get('codegen') or probe.meta.get('backend')})")
    return _finish(fig, path)


def plot_rates(probe: Probe, path=None):
    """Population rates of the spiking areas and the rate-level signals of F1 and VTA over
    the whole episode, with phase markers and the LF nodes' windows of a success."""
    fig = _figure(figsize=(8, 7))
    ax_r, ax_f1, ax_da, ax_lf = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2, 2, 2]})
    x = probe.centres
    for a, r in probe.rates.items():
        ax_r.step(x, r, where="mid", label=a)
    ax_r.set_ylabel("rate (Hz/neuron)")
    ax_r.legend(fontsize=7, loc="upper right")
    for s in ("F1.setpoint_shoulder", "F1.setpoint_elbow"):
        ax_f1.step(x, probe.signals[s], where="mid", label=s.split(".", 1)[1])
    ax_f1.set_ylabel("F1 (rad)")
    ax_f1.legend(fontsize=7)
    for s in ("VTA.dopamine", "VTA.expectation"):
        ax_da.step(x, probe.signals[s], where="mid", label=s.split(".", 1)[1])
    ax_da.set_ylabel("VTA")
    ax_da.legend(fontsize=7)
    nodes = _plot_lf_windows(ax_lf, probe)
    ax_lf.set_ylabel("LF nodes" if nodes else "LF (no success)")
    for k, ax in enumerate((ax_r, ax_f1, ax_da, ax_lf)):
        _phase_markers(ax, probe, labels=(k == 0))
    ax_lf.set_xlabel("episode time (s); movement onset at 0")
    return _finish(fig, path)


def _plot_lf_windows(ax, probe: Probe) -> list:
    """One bar per LF node with a time window (thesis §6.2), labelled with its category
    and head; returns those nodes."""
    nodes = [n for n in probe.lf_nodes if n["window"] is not None]
    for k, n in enumerate(nodes):
        w0, w1 = n["window"]
        ax.plot([w0, max(w1, w0 + 1e-3)], [k, k], lw=4)
        ax.text(w0, k + 0.2, f"{n['category']} {n['head']}", fontsize=6)
    ax.set_yticks([])
    return nodes


def plot_recognition(probe: Probe, path=None, min_rate: float = 0.5):
    """The recognition pathway over the episode (thesis §5.1.2, §7.4): per area (STS, PF,
    F5m) the rates of the pools that were active (peak over ``min_rate`` Hz), its reports
    (onset markers, attended in colour), the episode's phases and the LF nodes' windows."""
    areas = probe.recognition_areas
    if not areas:
        raise ParameterError("plot_recognition.probe", "no recognition areas", "a probe made with a recognition pathway")
    fig = _figure(figsize=(8, 2.0 * len(areas) + 2.2))
    axs = fig.subplots(len(areas) + 1, 1, sharex=True, squeeze=False,
                       gridspec_kw={"height_ratios": [3] * len(areas) + [2]})[:, 0]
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
        ax.set_ylabel(f"{a}\n(Hz/neuron)")
        if shown:
            ax.legend(fontsize=6, loc="upper left")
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
            xm, ym = x0, y0 + 0.55
        else:
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                        arrowprops=dict(arrowstyle="-|>", color=col, lw=lw, ls=style.get(p.kind, "-"),
                                        shrinkA=22, shrinkB=22, connectionstyle="arc3,rad=0.12"))
            xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
        if p.plastic:
            ax.text(xm, ym + 0.07, "plastic", color="tab:red", fontsize=7, ha="center", va="bottom")
    for n, (x, y) in pos.items():
        area = not n.islower() or n == "spinal PID"
        ax.text(x, y, n, ha="center", va="center", fontsize=9,
                bbox=dict(boxstyle="round", fc="lightyellow" if area else "white", ec="k" if area else "0.6"))
    ax.set_xlim(-0.6, max(x for x, _ in pos.values()) + 0.6)
    ax.set_ylim(-0.4, 3.8)
    ax.axis("off")
    ax.set_title("wiring (solid excitatory, dashed dopamine, dotted efference; red = plastic)", fontsize=9)
    return _finish(fig, path)
