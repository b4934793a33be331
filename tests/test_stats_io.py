"""Confidence intervals against known values; atomic writes leave no partial file."""
import json

import numpy as np
import pytest

from neurocausal import ParameterError
from neurocausal.episode import Episode
from neurocausal.io import atomic_write_bytes, atomic_write_json
from neurocausal.stats import mean_ci, pooled_rate, wilson_ci


def test_wilson_matches_reference():
    # Reference: 24/30 (the thesis's table 4.1), 95%: (0.6269, 0.9049) from the closed form.
    lo, hi = wilson_ci(24, 30)
    assert lo == pytest.approx(0.6269, abs=1e-3) and hi == pytest.approx(0.9049, abs=1e-3)
    assert wilson_ci(30, 30)[1] == pytest.approx(1.0) and wilson_ci(0, 30)[0] == pytest.approx(0.0, abs=1e-12)


def test_mean_ci_and_pooled():
    ci = mean_ci([1.0, 2.0, 3.0])
    # t(0.975, 2) = 4.3027; s = 1; half width 4.3027 / sqrt(3) = 2.4841
    assert ci["mean"] == 2.0 and ci["ci_high"] == pytest.approx(4.4841, abs=1e-3)
    p = pooled_rate([9, 10], [10, 10])
    assert p["mean"] == pytest.approx(0.95) and p["trials"] == 20
    with pytest.raises(ParameterError):
        mean_ci([])
    with pytest.raises(ParameterError):
        wilson_ci(5, 3)


def test_atomic_write_replaces_whole_file_and_cleans_up(tmp_path):
    path = tmp_path / "r.json"
    atomic_write_json(path, {"a": np.float64(1.5), "b": np.arange(3)})
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [0, 1, 2]}

    with pytest.raises(TypeError):
        atomic_write_json(path, {"bad": object()})
    # the old content survives a failed write, and no temporary file is left behind
    assert json.loads(path.read_text())["a"] == 1.5
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
    atomic_write_bytes(path, b"{}")
    assert path.read_text() == "{}"


def test_episode_to_dict_is_json():
    ep = Episode("touch", 0, "tube", "tube", (0.3, 0.1), goal=np.array([0.1, 0.2]))
    ep.add_phase("plan_reach", "F2/F4", -0.2, 0.0, goal=[0.1, 0.2])
    d = ep.to_dict()
    json.dumps(d)
    assert d["timeline"][0]["area"] == "F2/F4" and ep.phases(area="F2/F4")[0].name == "plan_reach"


def test_intervals_stay_within_what_the_quantity_can_be():
    """A rate's intervals lie in [0, 1], exactly 1 (0) at n (0) successes; a count's above its
    least possible value (issue 20: 'ci_high 1.385', 'attempts [t95 -432, 1296]')."""
    from neurocausal.stats import mean_ci, pooled_rate, wilson_ci

    assert wilson_ci(30, 30)[1] == 1.0 and wilson_ci(0, 30)[0] == 0.0
    r = pooled_rate([10, 3], [10, 10])                  # per-seed 1.0 and 0.3: t95 runs past 1
    assert 0.0 <= r["ci_low"] <= r["mean"] <= r["ci_high"] <= 1.0 and r["ci_high"] == 1.0
    c = mean_ci([100, 1000], bounds=(40, None))
    assert c["ci_low"] == 40 and c["ci_high"] > 1000
    assert mean_ci([100, 1000])["ci_low"] < 0          # unbounded: the plain t-interval


def test_progress_in_a_log_is_periodic_lines(capsys):
    """Not a terminal: one line per interval and one at the end; -q (disabled): nothing."""
    from neurocausal.progress import LogProgress, progress_bar

    bar = LogProgress(4, "grasp attempts (seed 0)", every=0.0)
    for k in range(4):
        bar.set_postfix_str(f"{k} stable grasps")
        bar.update(1)
    bar.close()
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 5 and lines[-1].startswith("grasp attempts (seed 0): 4/4 (100 %), 3 stable grasps")
    assert "done in" in lines[-1] and "ETA" in lines[0]
    quiet = progress_bar(4, "x", enabled=False)
    quiet.update(4)
    quiet.close()
    assert capsys.readouterr().err == ""
