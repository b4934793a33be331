"""Smoke runs of the issue-7 studies (``--quick``, rate realisation, one seed) and the
numpy decoder of the predictions study.

The quick runs check the JSON records and figures exist and say which executor made them;
their numbers are not the studies' (a 20-touch agent, a few trials per action).
"""
import json
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "studies"))
pytest.importorskip("neurocausal.circuits.recognition")
import predictions  # noqa: E402
import syntax_mapping  # noqa: E402


def test_nearest_centroid_decoder_separates_and_respects_chance():
    rng = np.random.default_rng(0)
    y = np.repeat(predictions.ACTIONS, 12)
    centres = {"grasp": [0, 0], "squash": [5, 0], "bend": [0, 5]}
    X = np.array([centres[a] for a in y]) + rng.normal(0, 0.5, (len(y), 2))
    d = predictions.nearest_centroid_cv(X, y, folds=4, repeats=3, rng=rng)
    assert d["accuracy"] > 0.95 and d["trials"] == 36 and np.sum(d["confusion"]) == 3 * 36
    # a silent area (constant features) decodes at chance, not at 100 % or 0 %
    flat = predictions.nearest_centroid_cv(np.zeros((len(y), 3)), y, folds=4, repeats=20, rng=rng)
    assert abs(flat["accuracy"] - 1 / 3) < 0.12


def test_welch_difference():
    d = predictions.welch_diff([1.0, 2.0, 3.0, 4.0], [0.0, 0.5, 1.0, 1.5])
    assert d["diff"] == pytest.approx(1.75) and d["ci_low"] < 1.75 < d["ci_high"]


def test_predictions_quick(tmp_path):
    predictions.main(["--quick", "--backend", "rate", "--seeds", "1", "--jobs", "1", "--agent", "scripted",
                      "--out", str(tmp_path)])
    rec = json.loads((tmp_path / "predictions.json").read_text())
    assert rec["config"]["executor"] in ("scripted", "trained") and rec["seeds"] == [0]
    m = rec["measured"]["actions"]
    assert set(m["trials_per_action"]) == {"grasp", "squash", "bend"}
    if m.get("rates"):
        assert set(m["decoding"]) >= {"STS", "PF", "F5m", "F2/F4", "F1"}
    assert set(rec["measured"]["perturbation"]) == {"control", "no_update", "online_update"}
    for f in ("fig_rates_bars.png", "fig_decoding.png", "fig_timecourses.png", "fig_perturbation.png",
              "predictions_trials.npz", "probe_squash.npz", "probe_bend_recognition.png"):
        assert (tmp_path / f).exists(), f
    from neurocausal.probe import RECOGNITION_AREAS, Probe

    pr = Probe.load_npz(tmp_path / "probe_squash.npz")
    assert set(RECOGNITION_AREAS) <= set(pr.areas) and rec["probes"]["squash"]["areas"] == list(pr.areas)


def test_syntax_mapping_quick(tmp_path):
    syntax_mapping.main(["--quick", "--backend", "rate", "--seeds", "1", "--agent", "scripted", "--out", str(tmp_path)])
    rec = json.loads((tmp_path / "syntax_mapping.json").read_text())
    m = rec["measured"]
    assert rec["config"]["executor"] == "scripted" and m["episodes"] == len(syntax_mapping.CATEGORIES)
    # the change-of-state heads always match the pathway (the LF reads the same events)
    assert m["effect_head_consistency"]["rate"] == 1.0
    assert m["by_category"]["observed bend"]["sentences"] == {"the lever bent": 1}
    assert (tmp_path / "consistency.png").exists() and list(tmp_path.glob("lf_*.png"))


def test_syntax_mapping_quick_with_the_trained_agent(tmp_path):
    """--agent trained: stage 1-3 trained briefly (rate), the agent choosing its plan on each
    object; the JSON says so."""
    from _executors import trained_supported

    if not trained_supported():
        pytest.skip("neurocausal.causative (the trained causative agent) is not available")
    syntax_mapping.main(["--quick", "--backend", "rate", "--seeds", "1", "--agent", "trained", "--out", str(tmp_path)])
    rec = json.loads((tmp_path / "syntax_mapping.json").read_text())
    assert rec["config"]["executor"] == "trained"
    assert rec["per_seed"][0]["training"]["causative_attempts"] == 90
    m = rec["measured"]
    assert m["effect_head_consistency"]["rate"] == 1.0 and "lever (agent's choice)" in m["by_category"]
