"""Rendering for people: draw a snapshot with matplotlib, write a GIF of a trial.

Reads only `World.snapshot` dictionaries (shape geometry in world coordinates), so a trial
can be drawn after it ran. matplotlib is imported lazily (the Agg backend).
"""
from __future__ import annotations

import os
import tempfile

from neurocausal.errors import ParameterError, check_int

_COLOURS = {"arm": "#c47a4a", "table": "#7a5c3a", "shelf": "#999999"}
_OBJECT_COLOURS = {"tube": "#2a7ab0", "squashable": "#3a9a4a", "lever": "#b03a8a"}


def _colour(role: str) -> str:
    if role.startswith("object:"):
        return _OBJECT_COLOURS.get(role[7:].split("_")[0], "#555555")
    return _COLOURS.get(role, "#555555")


def draw_frame(ax, snapshot: dict, xlim=(-0.25, 0.75), ylim=(-0.47, 0.6), title: str | None = None):
    """Draw one snapshot on a matplotlib Axes (metres, shoulder frame)."""
    from matplotlib.patches import Circle, Polygon

    ax.clear()
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for kind, geom, radius, role in snapshot["shapes"]:
        c = _colour(role)
        if kind == "segment":
            x0, y0, x1, y1 = geom
            ax.plot([x0, x1], [y0, y1], color=c, lw=max(1.0, radius * 400), solid_capstyle="round")
        elif kind == "circle":
            ax.add_patch(Circle(geom, radius, color=c))
        else:
            ax.add_patch(Polygon(geom, closed=True, color=c))
    ax.plot([0], [0], "ko", ms=4)
    label = title or ""
    ev = ", ".join(f"{k} {o}" for k, o in snapshot.get("events", []) if k != "touch")
    ax.set_title(f"{label}  t={snapshot['time']:.2f} s  {ev}", fontsize=8)


def write_gif(snapshots, path: str, fps: int = 12, title: str | None = None, dpi: int = 60) -> str:
    """Write a GIF of a trial atomically (a temporary file, then os.replace). Returns path."""
    if not snapshots:
        raise ParameterError("write_gif.snapshots", len(snapshots), "a non-empty list of World.snapshot() dicts")
    check_int("write_gif.fps", fps, 1, 100)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(4, 4.2))
    anim = FuncAnimation(fig, lambda i: draw_frame(ax, snapshots[i], title=title), frames=len(snapshots))
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".gif", dir=d)
    os.close(fd)
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path
