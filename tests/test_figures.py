"""Figures that read (issue 20): every changed plot runs on small synthetic data and writes a
PNG; LF windows print negative times readably; GIFs come larger and with a scale bar.

All data here is made up (no training, no brian2 run): these tests check the drawing, in
seconds, not the numbers.
"""
import pathlib
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from neurocausal.probe import Probe  # noqa: E402
from neurocausal import probe_plots as PP  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "studies"))

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    p = pathlib.Path(path)
    return p.is_file() and p.read_bytes()[:8] == PNG


def _probe(recognition: bool = False, dopamine: bool = True) -> Probe:
    """A probe shaped like `probe_attempt`'s (1600 V1, 1600 F2/F4 on a 40 x 40 grid, a silent
    10-neuron inhibitory pool), with a touch and its dopamine."""
    rng = np.random.default_rng(0)
    bins = -0.2 + 0.01 * np.arange(33)
    nb = len(bins) - 1
    centres = 0.5 * (bins[1:] + bins[:-1])
    spikes = {"V1": (rng.integers(800, 900, 300).astype(np.int64), rng.uniform(-0.2, 0.0, 300)),
              "F2/F4": (rng.integers(400, 450, 50).astype(np.int64), rng.uniform(-0.2, 0.0, 50)),
              "F2/F4-inh": (np.zeros(0, np.int64), np.zeros(0))}
    n = {"V1": 1600, "F2/F4": 1600, "F2/F4-inh": 10}
    rates = {a: np.histogram(t, bins=bins)[0] / (n[a] * 0.01) for a, (_, t) in spikes.items()}
    sp = np.where(centres >= 0, -1.1, np.nan)
    signals = {"F1.setpoint_shoulder": sp, "F1.setpoint_elbow": -sp, "VTA.dopamine": np.zeros(nb),
               "VTA.expectation": np.zeros(nb)}
    phases = [{"name": "perceive", "area": "V1", "t_start": -0.2, "t_end": -0.2, "detail": {"centroid": [0.1, -0.3]}},
              {"name": "plan_reach", "area": "F2/F4", "t_start": -0.2, "t_end": 0.0, "detail": {}},
              {"name": "move", "area": "F1", "t_start": 0.0, "t_end": 0.12, "detail": {}},
              {"name": "touch", "area": "hand", "t_start": 0.105, "t_end": 0.105, "detail": {"score": 0.25}}]
    if dopamine:
        phases.append({"name": "dopamine", "area": "VTA", "t_start": 0.105, "t_end": 0.105,
                       "detail": {"dopamine": 0.23, "expectation": 0.02}})
    phases.append({"name": "learn", "area": "F2/F4", "t_start": 0.12, "t_end": 0.12, "detail": {}})
    lf = [{"category": "IP", "head": "PAST", "role": "", "circuits": [], "window": [-0.2, 0.12]},
          {"category": "DP", "head": "the", "role": "object", "circuits": ["V1"], "window": [-0.2, -0.2]},
          {"category": "VP", "head": "TOUCH", "role": "action", "circuits": [], "window": [-0.2, 0.12]},
          {"category": "DP", "head": "t", "role": "agent", "circuits": ["hand"], "window": [0.105, 0.11]}]
    meta = {"target": "tube", "outcome": "TOUCH", "codegen": "numpy", "radius": 1, "sentence": "the agent touched the tube"}
    if recognition:
        for a in ("STS", "PF", "F5m"):
            n[a] = 20
            rates[a] = np.where(centres > 0.05, 5.0, 0.0)
            signals[f"{a}.touch@tube"] = rates[a]
        meta["recognition"] = {"backend": "rate", "reports": [{"onset": 0.11, "f5m_onset": 0.12, "attended": True}]}
    counts = np.zeros(1600, np.int64)
    counts[420:425] = 5
    return Probe(spikes=spikes, n_neurons=n, bins=bins, rates=rates, signals=signals, phases=phases, lf_nodes=lf,
                 counts=counts, grid_shape=(40, 40), grid_low=np.array([-2.2, -0.1]), grid_high=np.array([2.0, 2.6]),
                 goal=np.array([-1.1, 1.8]), executed_goal=np.array([-1.1, 1.85]), meta=meta)


# -- probe figures ---------------------------------------------------------------------------

def test_probe_plots_write_pngs(tmp_path):
    pr = _probe(recognition=True)
    for name, fn in (("raster", PP.plot_raster), ("rates", PP.plot_rates), ("recognition", PP.plot_recognition),
                     ("snapshot", PP.plot_snapshot)):
        fn(pr, tmp_path / f"{name}.png")
        assert _is_png(tmp_path / f"{name}.png"), name
    PP.plot_wiring(None, tmp_path / "wiring.png")
    assert _is_png(tmp_path / "wiring.png")
    PP.plot_rates(_probe(dopamine=False), tmp_path / "rates_test_trial.png")
    assert _is_png(tmp_path / "rates_test_trial.png")


def test_raster_one_time_axis_receptive_rows_and_silent_pool():
    pr = _probe()
    fig = PP.plot_raster(pr)
    axs = fig.axes
    # the raster spans the probe's whole time axis, the one plot_rates uses
    assert axs[-1].get_xlim() == pytest.approx((pr.bins[0], pr.bins[-1]))
    assert PP.plot_rates(pr).axes[-1].get_xlim() == pytest.approx((pr.bins[0], pr.bins[-1]))
    # F2/F4 rows at their preferred shoulder angle (rad); the inhibitory pool says it is silent
    assert "shoulder (rad)" in axs[1].get_ylabel()
    assert axs[1].get_ylim()[0] < pr.grid_low[0] and axs[1].get_ylim()[1] > pr.grid_high[0]
    texts = [t.get_text() for t in axs[2].texts]
    assert any(t.startswith("0 spikes") for t in texts)
    # neuron (i, j) of a 40 x 40 grid is drawn at row i's preferred value (plus a within-row offset)
    grid = PP._grid_of(pr, "F2/F4")
    sp0 = (pr.grid_high[0] - pr.grid_low[0]) / 39
    y = PP._receptive_y([0, 39, 40 * 20], grid)
    assert y[0] == pytest.approx(pr.grid_low[0] - sp0 / 2)
    assert y[1] < pr.grid_low[0] + sp0 / 2 and y[2] == pytest.approx(pr.grid_low[0] + 20 * sp0 - sp0 / 2)


def test_phase_labels_do_not_overlap():
    # perceive and plan_reach both start at t = -0.2: they go to different rows
    assert PP._phase_levels([-0.2, -0.2, 0.0, 0.105, 0.105, 0.12], [0.05] * 6) == [0, 1, 0, 0, 1, 2]
    fig = PP.plot_raster(_probe())
    top = fig.axes[0]
    ys = {t.get_text(): t.get_position()[1] for t in top.texts if t.get_text() in ("perceive", "plan_reach")}
    assert len(ys) == 2 and ys["perceive"] != ys["plan_reach"]


def test_vta_dopamine_is_a_stem_at_its_time():
    pr = _probe()
    fig = PP.plot_rates(pr)
    ax_da = fig.axes[2]
    assert "reward units" in ax_da.get_ylabel()
    assert PP._dopamine_events(pr) == [(0.105, 0.23, 0.02, 0.25)]
    labels = ax_da.get_legend_handles_labels()[1]
    assert "dopamine D" in labels and "expectation V" in labels
    assert all(ax.get_ylabel() for ax in fig.axes)   # units / names on every axis


# -- LF windows ------------------------------------------------------------------------------

def test_lf_windows_read_with_negative_times():
    from neurocausal.syntax_tree import _fmt_window

    assert _fmt_window((-0.30, -0.20)) == "t = -0.30 to -0.20 s"
    assert _fmt_window((-0.10, 1.50)) == "t = -0.10 to 1.50 s"
    assert _fmt_window((1.10, 1.10)) == "t = 1.10 s"
    assert _fmt_window(None) == "t: ?"
    assert "--" not in _fmt_window((-0.3, -0.2))


# -- GIFs ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def snapshots():
    from neurocausal.worlds import World

    w = World(objects=("tube",))
    w.reset(seed=1)
    return [w.snapshot(), w.snapshot()]


def test_write_gif_default_and_larger_with_scale_bar(tmp_path, snapshots):
    from PIL import Image

    from neurocausal.worlds.render import frame_size, write_gif

    write_gif(snapshots, str(tmp_path / "default.gif"))
    assert Image.open(tmp_path / "default.gif").size == (240, 252) == frame_size()
    write_gif(snapshots, str(tmp_path / "big.gif"), title="touch", width_px=480, scale_bar=0.1)
    assert Image.open(tmp_path / "big.gif").size == (480, 504) == frame_size(480)


def test_scale_bar_is_drawn_and_checked(snapshots):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from neurocausal.errors import ParameterError
    from neurocausal.worlds.render import draw_frame, write_gif

    ax = Figure().subplots()
    draw_frame(ax, snapshots[0], scale_bar=0.1)
    assert "10 cm" in [t.get_text() for t in ax.texts]
    with pytest.raises(ParameterError, match="scale_bar"):
        write_gif(snapshots, "unused.gif", scale_bar=2.0)


def test_write_mp4_skips_cleanly_without_ffmpeg(tmp_path, snapshots, monkeypatch):
    from neurocausal.worlds import render

    monkeypatch.setattr(render, "ffmpeg_available", lambda: False)
    assert render.write_mp4(snapshots, str(tmp_path / "t.mp4")) is None
    assert not list(tmp_path.iterdir())


@pytest.mark.skipif(not __import__("neurocausal.worlds.render", fromlist=["x"]).ffmpeg_available(),
                    reason="ffmpeg not installed")
def test_write_mp4_with_ffmpeg(tmp_path, snapshots):
    from neurocausal.worlds.render import write_mp4

    p = write_mp4(snapshots, str(tmp_path / "t.mp4"), width_px=320)
    assert p is not None and pathlib.Path(p).stat().st_size > 0


# -- study figures ---------------------------------------------------------------------------

def _touch_result(n_seeds=3):
    per_seed = []
    for s in range(n_seeds):
        te = [0, 10, 20, 30]
        per_seed.append({
            "seed": s, "attempts": 300 + 10 * s, "touch_events": 30,
            "curve": {"touch_events": te, "attempts": [0, 100 + s, 200, 300 + 10 * s],
                      "test_error_m": [0.3, 0.15, 0.1 + 0.01 * s, 0.08], "train_error_m": [np.nan, 0.005, 0.01, 0.015]},
            "test": [{"success": k < 8} for k in range(10)], "test_successes": 8,
            "grid": [{"x": 0.4 + 0.05 * k, "y": 0.0, "success": k % 2 == 0} for k in range(4)]})
    return {"thesis": {"test_success_rate": 0.8}, "per_seed": per_seed, "measured": {"grid_success_rate": 0.5},
            "config": {"backend": "rate", "window": 50, "curve_every": 10}}


def test_reach_to_touch_plot(tmp_path):
    import reach_to_touch as rt

    paths = rt.plot(_touch_result(), tmp_path)
    assert [p.name for p in paths] == ["success_vs_attempts.png", "fig4_4_test_error.png", "fig4_5_train_error.png",
                                       "fig4_6_grid_success.png"]
    assert all(_is_png(p) for p in paths)


def test_log_ticks_are_plain_numbers():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    import reach_to_touch as rt

    ax = Figure().subplots()
    ax.plot([0, 1], [8, 30])
    ax.set_yscale("log")
    rt._log_ticks(ax, [8, 30])
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert {"10", "20"} <= set(labels)
    assert all(float(t) > 0 for t in labels)   # plain numbers, not "2x10^1"
    # geometric mean and a positive interval over seeds
    xs, m, lo, hi = rt._mean_band([([0, 10], np.array([1.0, 2.0])), ([0, 10], np.array([4.0, 2.0]))])
    assert m[0] == pytest.approx(2.0) and lo[0] > 0 and hi[0] > m[0]


def test_reach_to_grasp_success_overview(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import reach_to_grasp as rg
    from neurocausal.io import atomic_savefig

    log = [{"outcome": "STABLE_GRASP" if k % 3 else "UNSTABLE_GRASP"} for k in range(40)]
    per_seed = [{"seed": s, "train_log_random": log, "train_log_grid": log[:20], "trials": 10, "tests": {},
                 "random_successes": 5, "grid_successes": 6,
                 "random_training": {"attempts": 120, "grasps": 40, "stable": 26}} for s in range(2)]
    result = {"thesis": rg.THESIS, "per_seed": per_seed, "config": {"backend": "rate"}}
    p = rg._fig_success_vs_attempts(result, tmp_path, plt, atomic_savefig)
    assert _is_png(p)


def test_causative_success_overview(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import causative_actions as ca
    from neurocausal.io import atomic_savefig

    curve = {"attempt": list(range(5, 60, 3)), "success": list(np.linspace(0, 0.9, len(range(5, 60, 3))))}
    table = {"grasp": 0.9, "squash": 1.0, "bend": 0.7, "trials": {"grasp": 3, "squash": 3, "bend": 3}}
    per_seed = [{"seed": s, "curves": {"positive": {k: curve for k in ca.KINDS}}, "table": {"restricted": table}}
                for s in range(2)]
    result = {"thesis": ca.THESIS, "per_seed": per_seed, "config": {"backend": "rate", "window": 30}}
    p = ca._fig_success_vs_attempts(result, tmp_path, plt, atomic_savefig)
    assert _is_png(p)
