"""cIPS reads the attended object's shape at foveal resolution (worlds/camera.py): the
features separate the tube from the squashable at every placement, where the retina's own
mask did not; the centroid (V1's input) is the retina's, unchanged."""
from __future__ import annotations

import numpy as np
import pytest

from neurocausal.errors import ParameterError
from neurocausal.worlds import World
from neurocausal.worlds.camera import Camera, CameraConfig


def _features(kind, fovea, n=15):
    w = World(objects=(kind,))
    cam = Camera(CameraConfig(fovea=fovea))
    rng = np.random.default_rng(1)
    rows = []
    for i in range(n):
        pl = w.sample_placement(rng, "restricted", kind)
        w.reset(seed=i, options={"placements": {kind: tuple(pl)}})
        p = cam.percept(w.objects[kind].shapes)
        rows.append((p.area * 1e4, p.elongation, *p.centroid))
    return np.array(rows)


def test_foveal_features_separate_tube_and_squashable():
    tube, squash = _features("tube", 4), _features("squashable", 4)
    # measured: elongation tube <= 0.031, squashable >= 0.143; area 12.6 vs 18.3 cm^2
    assert tube[:, 1].max() + 0.05 < squash[:, 1].min()
    assert tube[:, 0].max() + 2.0 < squash[:, 0].min()
    # the tube's true area (pi r^2) within 3 % (the retina's mask quantises it by pixels)
    r = World(objects=("tube",)).config.tube.radius
    np.testing.assert_allclose(tube[:, 0], np.pi * r * r * 1e4, rtol=0.03)


def test_fovea_leaves_the_centroid_alone():
    a, b = _features("squashable", 4, n=5), _features("squashable", 1, n=5)
    np.testing.assert_array_equal(a[:, 2:], b[:, 2:])
    assert np.ptp(b[:, 0]) > np.ptp(a[:, 0])      # the retina's mask: areas jump by pixel rows


def test_fovea_is_validated():
    with pytest.raises(ParameterError):
        CameraConfig(fovea=0)
