"""Rendering for people: draw a snapshot with matplotlib, write a GIF (or, with ffmpeg, an
MP4) of a trial, at the default 240 x 252 px or larger (``width_px``), with a scale bar.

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


_FIGSIZE = (4.0, 4.2)   # inches: the GIF's aspect (width, height)
_DEFAULT_DPI = 60       # 240 x 252 px, the default GIF


def _scale_bar(ax, length_m: float, xlim, ylim, fontsize: float) -> None:
    """A horizontal bar of ``length_m`` metres in the lower left corner, labelled in cm."""
    x0 = xlim[0] + 0.05 * (xlim[1] - xlim[0])
    y0 = ylim[0] + 0.05 * (ylim[1] - ylim[0])
    ax.plot([x0, x0 + length_m], [y0, y0], color="k", lw=2.5, solid_capstyle="butt")
    cm = 100 * length_m
    ax.text(x0 + length_m / 2, y0 + 0.015 * (ylim[1] - ylim[0]), f"{cm:g} cm", ha="center", va="bottom",
            fontsize=fontsize)


def draw_frame(ax, snapshot: dict, xlim=(-0.25, 0.75), ylim=(-0.47, 0.6), title: str | None = None,
               scale_bar: float | None = None, fontsize: float = 8):
    """Draw one snapshot on a matplotlib Axes (metres, shoulder frame).

    ``scale_bar``: length in metres of a scale bar drawn in the lower left (None: none);
    ``fontsize``: of the title and the bar's label, points.
    """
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
    if scale_bar is not None:
        _scale_bar(ax, scale_bar, xlim, ylim, 0.85 * fontsize)
    label = title or ""
    ev = ", ".join(f"{k} {o}" for k, o in snapshot.get("events", []) if k != "touch")
    ax.set_title(f"{label}  t={snapshot['time']:.2f} s  {ev}", fontsize=fontsize)


def _frame_options(fps, width_px, scale_bar, dpi, what: str):
    check_int(f"{what}.fps", fps, 1, 100)
    if width_px is not None:
        check_int(f"{what}.width_px", width_px, 120, 4000)
        dpi = width_px / _FIGSIZE[0]
    if scale_bar is not None and not (0 < float(scale_bar) <= 0.5):
        raise ParameterError(f"{what}.scale_bar", scale_bar, "a length in metres in (0, 0.5], or None")
    return dpi


def frame_size(width_px: int | None = None, dpi: int = _DEFAULT_DPI) -> tuple:
    """``(width, height)`` in pixels of the frames `write_gif` / `write_mp4` write."""
    d = width_px / _FIGSIZE[0] if width_px is not None else dpi
    return int(round(_FIGSIZE[0] * d)), int(round(_FIGSIZE[1] * d))


def _animate(snapshots, title, scale_bar, fontsize):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    fig, ax = plt.subplots(figsize=_FIGSIZE)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.92)   # the scene fills the frame
    anim = FuncAnimation(fig, lambda i: draw_frame(ax, snapshots[i], title=title, scale_bar=scale_bar,
                                                   fontsize=fontsize), frames=len(snapshots))
    return plt, fig, anim


def _save_atomic(anim, plt, fig, path: str, suffix: str, writer, dpi) -> str:
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=suffix, dir=d)
    os.close(fd)
    try:
        anim.save(tmp, writer=writer, dpi=dpi)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def write_gif(snapshots, path: str, fps: int = 12, title: str | None = None, dpi: int = _DEFAULT_DPI,
              width_px: int | None = None, scale_bar: float | None = None, fontsize: float = 10) -> str:
    """Write a GIF of a trial atomically (a temporary file, then os.replace). Returns path.

    Parameters
    ----------
    snapshots : list of `World.snapshot` dicts
    fps : int, frames per second
    title : str, optional, before the time on each frame
    dpi : int
        Resolution; the default 60 gives 240 x 252 px frames (`frame_size`).
    width_px : int, optional
        Frame width in pixels (height 1.05 times it); overrides ``dpi``. Fonts scale
        with it: ``width_px=640`` gives 640 x 672 px frames with readable titles.
    scale_bar : float, optional
        Length in metres of a scale bar in the lower left (e.g. 0.1: "10 cm").
    fontsize : float, points, of the title (and the bar's label)
    """
    if not snapshots:
        raise ParameterError("write_gif.snapshots", len(snapshots), "a non-empty list of World.snapshot() dicts")
    dpi = _frame_options(fps, width_px, scale_bar, dpi, "write_gif")
    from matplotlib.animation import PillowWriter

    plt, fig, anim = _animate(snapshots, title, scale_bar, fontsize)
    return _save_atomic(anim, plt, fig, path, ".gif", PillowWriter(fps=fps), dpi)


def ffmpeg_available() -> bool:
    """Whether matplotlib can find ffmpeg (what `write_mp4` needs)."""
    try:
        from matplotlib.animation import FFMpegWriter
    except ImportError:   # pragma: no cover - matplotlib always has it
        return False
    return bool(FFMpegWriter.isAvailable())


def write_mp4(snapshots, path: str, fps: int = 12, title: str | None = None, dpi: int = _DEFAULT_DPI,
              width_px: int | None = 640, scale_bar: float | None = 0.1, fontsize: float = 10) -> str | None:
    """Write an MP4 (H.264) of a trial atomically when ffmpeg is present; returns the path,
    or None without writing anything when it is absent (`ffmpeg_available`). Parameters as
    `write_gif` (defaults: 640 px wide, a 10 cm scale bar; the width is rounded down to
    a multiple of 40 px, so that both sides are even, as H.264 needs)."""
    if not snapshots:
        raise ParameterError("write_mp4.snapshots", len(snapshots), "a non-empty list of World.snapshot() dicts")
    if width_px is not None:   # H.264 needs even sides: a multiple of 40 px wide is 42k px high
        width_px = max(120, width_px - width_px % 40)
    dpi = _frame_options(fps, width_px, scale_bar, dpi, "write_mp4")
    if not ffmpeg_available():
        return None
    from matplotlib.animation import FFMpegWriter

    plt, fig, anim = _animate(snapshots, title, scale_bar, fontsize)
    writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    return _save_atomic(anim, plt, fig, path, ".mp4", writer, dpi)
