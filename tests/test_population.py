"""Population codes and readouts (thesis §4.3.3, figs 4.7-4.9)."""
import numpy as np
import pytest

from neurocausal.errors import ParameterError
from neurocausal.population import GridCode, PopulationCode, SerialReadout


def test_encode_peaks_at_preferred_and_batches():
    code = PopulationCode(40, -1, 1)
    r = code.encode(code.preferred[7])
    assert r.shape == (40,) and np.argmax(r) == 7 and r[7] == pytest.approx(1.0, abs=1e-12)
    assert np.all((r >= 0) & (r <= 1))
    assert code.sigma == pytest.approx(code.spacing)
    assert code.encode(np.array([0.1, 0.2, 0.3])).shape == (3, 40)
    grid = GridCode((20, 20))
    assert grid.n == 400 and grid.preferred.shape == (400, 2)
    g = grid.encode(grid.preferred[123])
    assert np.argmax(g) == 123 and g.max() == pytest.approx(1.0, abs=1e-12)
    assert grid.encode(np.zeros((5, 2))).shape == (5, 400)


def test_wta_local_recovers_encoded_values():
    # Tolerance 0.1 spacing: the +-2 neighbourhood truncates the Gaussian asymmetrically
    # between grid points, a bias below a tenth of the spacing (measured 0.05).
    code = PopulationCode(40, -1, 1)
    xs = np.random.default_rng(0).uniform(-0.9, 0.9, 200)
    err = np.abs(code.decode(code.encode(xs)) - xs)
    assert err.max() < 0.1 * code.spacing
    grid = GridCode((40, 40), low=(-1.5, 0.0), high=(1.5, 2.5))
    ps = np.random.default_rng(1).uniform((-1.3, 0.2), (1.3, 2.3), (200, 2))
    err2 = np.abs(grid.decode(grid.encode(ps)) - ps) / grid.spacing
    assert err2.max() < 0.1


def test_two_modes_wta_local_picks_one_mean_returns_midpoint():
    # Exact (atol 1e-9): both modes sit on preferred values, so each local window is symmetric.
    code = PopulationCode(41, -1, 1)  # spacing 0.05, -0.6 and 0.6 are preferred values
    act = code.encode(-0.6) + code.encode(0.6)
    assert code.decode(act, method="wta_local") == pytest.approx(-0.6, abs=1e-9)
    assert code.decode(act, method="mean") == pytest.approx(0.0, abs=1e-9)
    # A slightly stronger second mode wins, still unmixed.
    assert code.decode(code.encode(-0.6) + 1.1 * code.encode(0.6)) == pytest.approx(0.6, abs=1e-9)


def test_grid_two_arm_solutions_not_averaged():
    grid = GridCode((41, 41), low=(-1, -1), high=(1, 1))
    up, down = np.array([0.5, 0.6]), np.array([-0.3, -0.6])   # elbow up / elbow down
    act = grid.encode(up) + 0.95 * grid.encode(down)
    np.testing.assert_allclose(grid.decode(act), up, atol=1e-9)
    mid = (up + 0.95 * down) / 1.95
    np.testing.assert_allclose(grid.decode(act, method="mean"), mid, atol=1e-9)


def test_serial_readout_never_mixes_two_valid_solutions():
    # Valid (a, b) pairs and how often each succeeded. Per-component frequencies favour
    # a = -0.5 (1.0 + 0.5) and b = 0.5 (0.9 + 0.9): independent readouts give (-0.5, 0.5),
    # which is not a valid pair. Conditional readout gives (-0.5, -0.5).
    code = PopulationCode(41, -1, 1)
    pairs = {(-0.5, -0.5): 1.0, (-0.5, 0.0): 0.5, (0.25, 0.5): 0.9, (0.75, 0.5): 0.9}
    joint = sum(w * np.outer(code.encode(a), code.encode(b)) for (a, b), w in pairs.items())
    a_ind = code.decode(joint.sum(axis=1))
    b_ind = code.decode(joint.sum(axis=0))
    assert (round(a_ind, 6), round(b_ind, 6)) not in pairs  # the parallel readout mixes
    a, b = SerialReadout.decode_joint(joint, code, code)
    assert (round(a, 6), round(b, 6)) in pairs

    # The same with stages (the fig 4.8 structure): stage 2 sees component 1.
    def stage1(x, prev):
        return joint.sum(axis=1)

    def stage2(x, prev):
        return joint[int(np.argmin(np.abs(code.preferred - prev[0])))]

    ro = SerialReadout([code, code], [stage1, stage2])
    a2, b2 = ro.decode(None)
    assert (round(a2, 6), round(b2, 6)) in pairs and len(ro.activities) == 2


def test_zero_activity_decodes_to_nan():
    code = PopulationCode(10)
    assert np.isnan(code.decode(np.zeros(10)))
    assert np.all(np.isnan(GridCode((5, 5)).decode(np.zeros(25))))


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: PopulationCode(1), "PopulationCode.n"),
        (lambda: PopulationCode(10, 1, -1), "low/high"),
        (lambda: PopulationCode(10, sigma=-0.1), "PopulationCode.sigma"),
        (lambda: PopulationCode(10).encode(np.nan), "encode.x"),
        (lambda: PopulationCode(10).decode(np.ones(9)), "decode.activity"),
        (lambda: PopulationCode(10).decode(-np.ones(10)), "decode.activity"),
        (lambda: PopulationCode(10).decode(np.full(10, np.inf)), "decode.activity"),
        (lambda: PopulationCode(10).decode(np.ones(10), method="median"), "decode.method"),
        (lambda: PopulationCode(10).decode(np.ones(10), radius=-1), "decode.radius"),
        (lambda: GridCode((20,)), "GridCode.shape"),
        (lambda: GridCode((5, 5)).encode([1.0, 2.0, 3.0]), "GridCode.encode.x"),
        (lambda: SerialReadout.decode_joint(np.ones((3, 3)), PopulationCode(4), PopulationCode(4)), "joint"),
    ],
)
def test_errors_name_the_parameter(call, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")) as ei:
        call()
    assert isinstance(ei.value, ValueError)
