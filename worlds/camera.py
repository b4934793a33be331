"""A fixed eye and a retina image; the visual routine of thesis §4.2.2.

The eye looks at the vertical plane (orthographic, fixed relative to the shoulder: the
thesis's fixed retina). The attended object's shapes are rasterised onto a square retina of
``pixels x pixels``; the routine then reads from the *image* (not from the physics) the
centroid in retinal coordinates in [-1, 1]^2 (0 = the centre of the visual field, +y up)
and simple shape features for cIPS: area, elongation and orientation from the second
moments of the mask. Occlusion by the arm is not modelled (the attended object is drawn
alone).

The shape features are read at foveal resolution (``CameraConfig.fovea``): the attended
object is fixated, and the fovea resolves it ``fovea`` times finer than the retina's location
map, each pixel weighted by the fraction of it the object covers. At the retina's own
resolution (7.3 mm pixels) a 1 cm plate covers one or two rows of pixels depending on where
it falls, too coarse to tell the squashable's shape from the tube's (measurements:
see docs/notes/2026-12-17-docstring-history.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from neurocausal.errors import ParameterError, check_int, check_positive


@dataclass(frozen=True)
class CameraConfig:
    """The eye's field of view in the shoulder frame, and the retina's resolution.

    centre : (x, y) m, the point at the centre of the visual field; half_size : m.
    pixels : retina resolution (pixels per side): the centroid, V1's input.
    fovea : sub-samples per pixel side of the shape features (area, elongation,
        orientation; 1: the retina's own binary mask).
    """

    centre: tuple = (0.27, 0.02)  # m
    half_size: float = 0.47  # m: the field spans the whole workspace and the lever's rod
    pixels: int = 128
    fovea: int = 4

    def __post_init__(self):
        c = self.centre
        if not (isinstance(c, (tuple, list)) and len(c) == 2 and all(math.isfinite(float(v)) for v in c)):
            raise ParameterError("CameraConfig.centre", c, "a finite (x, y) pair")
        check_positive("CameraConfig.half_size", self.half_size)
        check_int("CameraConfig.pixels", self.pixels, 8, 1024)
        check_int("CameraConfig.fovea", self.fovea, 1, 16)


@dataclass(frozen=True)
class VisualPercept:
    """What the visual routine reports about one object (thesis §4.2.2).

    centroid : (2,) array in [-1, 1]^2 (NaN if the object is not in view);
    area : m^2 (pixel count times pixel area); elongation : 1 - minor/major axis ratio of
    the mask, in [0, 1]; orientation : rad of the major axis in (-pi/2, pi/2]; skew : the
    mask's third standardised moment along the major axis (its direction ``orientation``):
    > 0 when the bulk lies toward -axis and a thin tail toward +axis (a lever's box on one
    side of its rod), 0 for a symmetric shape; skew_across : the same moment across the
    major axis (along the direction +90 deg from ``orientation``, up for a level axis): > 0
    when a thin part sticks out on that side, < 0 on the other (a lever's stop under its rod);
    dispersion : Hu's first moment invariant of the mask, (mu20 + mu02) / mu00^2, the spread
    of the mask about its centroid per unit area: 1 / (2 pi) = 0.159 for a disc (the least of
    any shape), about 0.17 for a square, more for a shape with a hole or a thin part (the
    squashable's two plates, the lever's rod), whatever the object's size and orientation.
    0 when not in view.
    """

    centroid: np.ndarray
    area: float
    elongation: float
    orientation: float
    skew: float = 0.0
    skew_across: float = 0.0
    dispersion: float = 0.0

    @property
    def visible(self) -> bool:
        return self.area > 0


class Camera:
    """Rasterise shapes onto the retina and run the visual routine."""

    def __init__(self, config: CameraConfig):
        self.config = config
        n = config.pixels
        self.pixel = 2 * config.half_size / n
        cx, cy = config.centre
        # Pixel centres; row 0 is the top of the image.
        self.xs = cx - config.half_size + (np.arange(n) + 0.5) * self.pixel
        self.ys = cy + config.half_size - (np.arange(n) + 0.5) * self.pixel

    def to_retina(self, xy) -> np.ndarray:
        """World point (m) -> retinal coordinates (the image's [-1, 1]^2 frame)."""
        c, h = self.config.centre, self.config.half_size
        return (np.asarray(xy, dtype=float) - np.asarray(c)) / h

    def from_retina(self, uv) -> np.ndarray:
        c, h = self.config.centre, self.config.half_size
        return np.asarray(uv, dtype=float) * h + np.asarray(c)

    def _window(self, shape):
        """(c0, c1, r0, r1): the pixel columns and rows of a shape's bounding box, clipped
        to the retina; None when it lies outside."""
        n, bb = self.config.pixels, shape.bb
        c0 = max(0, int((bb.left - self.xs[0]) / self.pixel))
        c1 = min(n, int(math.ceil((bb.right - self.xs[0]) / self.pixel)) + 1)
        r0 = max(0, int((self.ys[0] - bb.top) / self.pixel))
        r1 = min(n, int(math.ceil((self.ys[0] - bb.bottom) / self.pixel)) + 1)
        return (c0, c1, r0, r1) if c0 < c1 and r0 < r1 else None

    def render(self, shapes) -> np.ndarray:
        """Boolean retina image (pixels, pixels) of the given pymunk shapes."""
        n = self.config.pixels
        img = np.zeros((n, n), dtype=bool)
        for s in shapes:
            win = self._window(s)
            if win is None:
                continue
            c0, c1, r0, r1 = win
            X, Y = np.meshgrid(self.xs[c0:c1], self.ys[r0:r1])
            img[r0:r1, c0:c1] |= _inside(s, X, Y)
        return img

    def coverage(self, shapes, samples: int) -> tuple:
        """Foveal image: the fraction of each retina pixel the shapes cover, from ``samples``
        x ``samples`` sub-samples per pixel, over the shapes' bounding box only.
        Returns (weights, x, y): flat arrays of the covered sub-pixels' weights and centres."""
        k = int(samples)
        sub = self.pixel / k
        masks = [(*w, s) for s in shapes if (w := self._window(s)) is not None]
        if not masks:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        c0, c1 = min(m[0] for m in masks), max(m[1] for m in masks)
        r0, r1 = min(m[2] for m in masks), max(m[3] for m in masks)
        offs = (np.arange(k) + 0.5) * sub - self.pixel / 2
        xs = (self.xs[c0:c1, None] + offs[None, :]).ravel()
        ys = (self.ys[r0:r1, None] - offs[None, :]).ravel()
        X, Y = np.meshgrid(xs, ys)
        inside = np.zeros(X.shape, dtype=bool)
        for *_, s in masks:
            inside |= _inside(s, X, Y)
        # a sub-sample is 1 / k^2 of its pixel: the weights sum to the covered pixel count
        return np.full(int(inside.sum()), 1.0 / (k * k)), X[inside], Y[inside]

    def locate(self, shapes) -> np.ndarray:
        """The foveal centroid of ``shapes`` in retinal coordinates (NaN out of view): where
        the eye sees a small thing such as the palm (`coverage`, ``config.fovea`` sub-samples
        per pixel side)."""
        wts, x, y = self.coverage(shapes, self.config.fovea)
        if wts.size == 0:
            return np.array([np.nan, np.nan])
        return self.to_retina((x.mean(), y.mean()))

    def percept(self, shapes) -> VisualPercept:
        """The visual routine: the centroid of the retina's mask (V1) and the moment features
        of the foveal image (cIPS; `coverage`, ``config.fovea`` sub-samples per pixel side)."""
        img = self.render(shapes)
        rows, cols = np.nonzero(img)
        if rows.size == 0:
            return VisualPercept(np.array([np.nan, np.nan]), 0.0, 0.0, 0.0)
        x = self.xs[cols]
        y = self.ys[rows]
        mx, my = x.mean(), y.mean()
        centroid = self.to_retina((mx, my))
        k = self.config.fovea
        area = float(rows.size * self.pixel ** 2)
        cell = self.pixel
        if k > 1:
            wts, x, y = self.coverage(shapes, k)
            if wts.size:
                area = float(wts.sum() * self.pixel ** 2)
                mx, my = x.mean(), y.mean()
                cell = self.pixel / k
        cxx = ((x - mx) ** 2).mean() + cell ** 2 / 12
        cyy = ((y - my) ** 2).mean() + cell ** 2 / 12
        cxy = ((x - mx) * (y - my)).mean()
        tr, det = cxx + cyy, cxx * cyy - cxy * cxy
        disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
        l1, l2 = tr / 2 + disc, max(tr / 2 - disc, 0.0)
        elong = 1.0 - math.sqrt(l2 / l1) if l1 > 0 else 0.0
        theta = 0.5 * math.atan2(2 * cxy, cxx - cyy)
        if theta <= -math.pi / 2:
            theta += math.pi
        u = (x - mx) * math.cos(theta) + (y - my) * math.sin(theta)   # along the major axis
        v = -(x - mx) * math.sin(theta) + (y - my) * math.cos(theta)  # across it (+90 deg)
        return VisualPercept(centroid, area, float(elong), float(theta), _skew(u), _skew(v), float(tr / area))


def _skew(u) -> float:
    """The third standardised moment of the coordinates ``u`` (0 for a point)."""
    m2 = float((u * u).mean())
    return float((u ** 3).mean() / m2 ** 1.5) if m2 > 0 else 0.0


def _inside(s, X, Y) -> np.ndarray:
    body = s.body
    if isinstance(s, pymunk.Circle):
        c = body.local_to_world(s.offset)
        return (X - c.x) ** 2 + (Y - c.y) ** 2 <= s.radius ** 2
    if isinstance(s, pymunk.Segment):
        a, b = body.local_to_world(s.a), body.local_to_world(s.b)
        dx, dy = b.x - a.x, b.y - a.y
        L2 = dx * dx + dy * dy
        t = np.clip(((X - a.x) * dx + (Y - a.y) * dy) / L2, 0.0, 1.0) if L2 > 0 else 0.0
        px, py = a.x + t * dx - X, a.y + t * dy - Y
        return px * px + py * py <= max(s.radius, 1e-4) ** 2
    if isinstance(s, pymunk.Poly):
        v = [body.local_to_world(p) for p in s.get_vertices()]
        inside = np.ones_like(X, dtype=bool)
        # Chipmunk polygons are convex and counter-clockwise.
        for (ax, ay), (bx, by) in zip(v, v[1:] + v[:1]):
            inside &= (bx - ax) * (Y - ay) - (by - ay) * (X - ax) >= 0
        return inside
    raise TypeError(f"cannot rasterise {type(s).__name__}")
