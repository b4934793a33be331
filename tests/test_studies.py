"""Every study smoke-runs with --quick (CONVENTIONS 12): the script runs end to end, writes
its JSON with the promised keys and its figures. Numbers from --quick are not the study's."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

STUDIES = pathlib.Path(__file__).resolve().parent.parent / "studies"


def _run(script, *args, timeout=300):
    out = subprocess.run([sys.executable, str(STUDIES / script), *args], capture_output=True, text=True,
                         timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    return out


def test_reach_to_touch_quick(tmp_path):
    out = _run("reach_to_touch.py", "--quick", "--backend", "rate", "--seeds", "2", "--jobs", "2",
               "--out", str(tmp_path))
    assert "Reach-to-touch" in out.stdout and "thesis" in out.stdout
    rec = json.loads((tmp_path / "reach_to_touch.json").read_text())
    for key in ("thesis", "measured", "config", "seeds", "versions", "elapsed_s", "per_seed"):
        assert key in rec
    m = rec["measured"]
    for key in ("test_success_rate", "grid_success_rate", "miss_distance_cm_median", "touch_events", "attempts"):
        assert key in m
    assert 0.0 <= m["test_success_rate"] <= 1.0 and 0.0 <= m["grid_success_rate"] <= 1.0
    assert m["touch_events"] == 40 and m["attempts"] >= 40
    # the record says which rule F2/F4 learned by, and its R-STDP's parameters
    reach = rec["config"]["reach_params"]
    assert reach["learning_rule"] == "rate-outstar" and reach["rstdp"]["pre_depression"] == 0.0
    # the reach goal's palm error: a distance per test, a seed's median each (cm; a palm
    # touching a 2 cm tube sits at least ~2 cm from its centre)
    ge = m["goal_error_cm"]
    assert 1.0 < ge["median"] <= ge["p90"] < 200 and len(ge["per_seed_median"]) == 2
    assert all(np.isfinite(t["goal_error_m"]) or t["outcome"] == "NONE" for r in rec["per_seed"] for t in r["test"])
    # grid success by the arm branch of the proposed goal: counts that add up to the records
    grid = [g for r in rec["per_seed"] for g in r["grid"]]
    e = m["grid_by_elbow"]
    assert {g["goal_elbow"] for g in grid} <= {-1, 0, 1}
    for name, sign in (("+1", 1), ("-1", -1)):
        mine = [g["success"] for g in grid if g["goal_elbow"] == sign]
        assert e[name]["trials"] == len(mine) and e[name]["successes"] == sum(mine)
    assert e["+1"]["trials"] + e["-1"]["trials"] > 0 and len(e["per_seed_share_-1"]) == 2
    assert rec["seeds"] == [0, 1] and rec["config"]["backend"] == "rate"
    for png in ("fig4_4_test_error.png", "fig4_5_train_error.png", "fig4_6_grid_success.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_grid_by_elbow_counts_each_branch():
    sys.path.insert(0, str(STUDIES))
    import reach_to_touch as rt

    grid = [{"success": True, "goal_elbow": 1}, {"success": False, "goal_elbow": -1},
            {"success": True, "goal_elbow": -1}, {"success": False, "goal_elbow": 0}]
    e = rt.grid_by_elbow([{"grid": grid}, {"grid": grid[:1]}])
    assert e["+1"] == {"successes": 2, "trials": 2, "rate": 1.0}
    assert e["-1"] == {"successes": 1, "trials": 2, "rate": 0.5}     # the silent reach is in neither
    assert e["per_seed_share_-1"] == [0.5, 0.0]
    assert rt.grid_by_elbow([{"grid": [{"success": True}]}]) == {}  # a record from before the field


def test_study_refuses_bad_arguments(tmp_path):
    out = subprocess.run([sys.executable, str(STUDIES / "reach_to_touch.py"), "--seeds", "0", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--seeds" in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_benchmark_prints_one_json_object():
    out = _run("benchmark.py", "--only", "world", "--quick", timeout=120)
    rec = json.loads(out.stdout)
    assert rec["physics_realtime_factor"] > 0 and rec["reset_s"] > 0 and "versions" in rec


def test_reach_to_grasp_quick(tmp_path):
    _run("reach_to_grasp.py", "--quick", "--backend", "rate", "--seeds", "1", "--out", str(tmp_path))
    rec = json.loads((tmp_path / "reach_to_grasp.json").read_text())
    m = rec["measured"]
    for key in ("random_success_rate", "grid_success_rate", "averaging_readout_success_rate",
                "population_readout_success_rate"):
        assert 0.0 <= m[key] <= 1.0, key
    assert 0.0 <= m["executed_goal_serial_success_rate"] <= 1.0
    assert set(m["readout_paired"]) == {"random", "grid", "executed_goal"}
    # issue 17: the learned map's baselines, same placements; the seed set and placement streams named
    assert set(m["baselines"]) == set(m["baselines_fixed"]) == {"random_plan", "constant_plan", "touch_only", "untrained",
                                                                 "constant_plan_best"}
    seed0 = rec["per_seed"][0]
    assert m["baselines_fixed"]["constant_plan_best"]["successes"] == max(
        seed0[k + "_successes"] for k in ("constant_plan", "constant_mode_0", "constant_mode_1"))
    assert all(0.0 <= b["mean"] <= 1.0 and b["trials"] == m["detail"]["random"]["trials"]
               for b in (*m["baselines"].values(), *m["baselines_fixed"].values()))
    # issue 18: the varied table (tube radius drawn per placement), its baselines in "baselines"
    assert 0.0 <= m["varied"]["random_success_rate"] <= 1.0 and 0.0 <= m["varied"]["grid_success_rate"] <= 1.0
    radii = rec["per_seed"][0]["varied"]["radius_m"]
    assert min(radii) >= 0.014 - 1e-9 and max(radii) <= 0.026 + 1e-9 and len(set(radii)) == len(radii)
    assert rec["config"]["varied_world"]["variation"]["tube_radius"] == 0.3
    assert rec["config"]["world"]["variation"]["tube_radius"] == 0.0
    assert rec["seed_set"] == "development" and "test" in rec["placement_streams"]
    assert rec["config"]["backend"] == "rate" and "versions" in rec
    assert list(tmp_path.glob("*.png"))


def test_paired_readout_comparison_counts_discordant_tests():
    """McNemar on the same placements: only the tests one readout grasped and the other did not count."""
    sys.path.insert(0, str(STUDIES))
    import reach_to_grasp as rg

    ok = [{"success": v} for v in (True, True, True, False, True, True, True, True, True, True)]
    bad = [{"success": v} for v in (True, False, False, False, False, False, False, False, False, True)]
    per_seed = [{"tests": {"a": ok, "b": bad}}]
    r = rg.paired(per_seed, "a", "b")
    assert r["only_a"] == 7 and r["only_b"] == 0
    assert r["mcnemar_p"] == pytest.approx(2 * 0.5 ** 7)   # exact two-sided binomial on 7 discordant pairs
    assert rg.paired(per_seed, "a", "a")["mcnemar_p"] == 1.0   # no discordant pair: no evidence


def test_recognition_delay_quick(tmp_path):
    """Issue 19 item 2's stage-3 sweep: every condition is measured with its constant-plan
    baseline; the record says the rule and where it was trained. Run in two parts, the second
    extending the first's record (``--extend``): the merged record keeps the first's numbers,
    and a condition the record has already is refused before anything runs."""
    first = tmp_path / "first"
    _run("recognition_delay.py", "--quick", "--seeds", "1", "--jobs", "1", "--conditions", "cofiring,0.2,1",
         "--out", str(first))
    old = json.loads((first / "recognition_delay.json").read_text())
    assert old["config"]["conditions"] == ["cofiring", "0.2", "1"]
    again = subprocess.run([sys.executable, str(STUDIES / "recognition_delay.py"), "--quick", "--seeds", "1",
                            "--conditions", "1,2", "--extend", str(first / "recognition_delay.json"),
                            "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "--conditions" in again.stderr and "1 are" in again.stderr, again.stderr
    other = subprocess.run([sys.executable, str(STUDIES / "recognition_delay.py"), "--quick", "--seeds", "1",
                            "--seed0", "5", "--conditions", "2", "--extend", str(first / "recognition_delay.json"),
                            "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=60)
    assert other.returncode == 2 and "lacks [5]" in other.stderr, other.stderr
    _run("recognition_delay.py", "--quick", "--seeds", "1", "--jobs", "1", "--conditions", "0.5,2",
         "--extend", str(first / "recognition_delay.json"), "--out", str(tmp_path))
    rec = json.loads((tmp_path / "recognition_delay.json").read_text())
    step = rec["config"]["extended_from"][-1]
    assert step["conditions_run_here"] == ["0.5", "2"] and step["conditions_in_it"] == ["cofiring", "0.2", "1"]
    for c in ("cofiring", "0.2", "1"):
        assert rec["per_seed"][0]["conditions"][c] == old["per_seed"][0]["conditions"][c]
        assert rec["measured"]["delay_sweep"][c] == old["measured"]["delay_sweep"][c]
    m = rec["measured"]
    assert set(m["delay_sweep"]) == {"cofiring", "0.2", "0.5", "1", "2"}
    for row in m["delay_sweep"].values():
        for which in ("learned_forced", "constant_plan"):
            assert set(row[which]) == {"grasp", "squash", "bend", "squash_bend"}
            assert all(0.0 <= v["mean"] <= 1.0 for v in row[which].values())
    assert set(m["drop_from_0.2s"]) == {"0.5", "1", "2"} and isinstance(m["within_5_points_at_1s"], bool)
    assert rec["config"]["learning_rule"] == "r-stdp" and rec["config"]["train_backend"] == "rate"
    assert (tmp_path / "fig_recognition_delay.png").stat().st_size > 1000


def test_plan_modes_finds_both_modes_of_a_bimodal_map():
    """Perturbations learned one way below the shoulder and another above: the two modes come
    back (to 0.01), while the mean lies between them, far from both; one mode gives one centre twice."""
    sys.path.insert(0, str(STUDIES))
    import reach_to_grasp as rg

    rng = np.random.default_rng(0)
    a, b = np.array([-0.8, 0.3]), np.array([0.05, 0.4])
    learned = np.vstack([a + 0.03 * rng.standard_normal((27, 2)), b + 0.03 * rng.standard_normal((33, 2))])
    modes = rg.plan_modes(rng.permutation(learned))
    modes = modes[np.argsort(modes[:, 0])]
    assert np.allclose(modes, [a, b], atol=0.02)
    assert min(np.linalg.norm(learned.mean(0) - m) for m in (a, b)) > 0.35
    one = rg.plan_modes(np.tile(a, (5, 1)))
    assert np.allclose(one, [a, a])
    runs = [{"constant_plan_successes": 5, "constant_mode_0_successes": 3, "constant_mode_1_successes": 7, "trials": 10},
            {"constant_plan_successes": 4, "constant_mode_0_successes": 9, "constant_mode_1_successes": 2, "trials": 10},
            {"constant_plan_successes": 8, "constant_mode_0_successes": 6, "constant_mode_1_successes": 6, "trials": 10}]
    assert rg._best_constant(runs)["constant_plan_best"]["successes"] == 7 + 9 + 8
    old = {"constant_plan_successes": 10, "trials": 10}   # a seed saved before the modes were measured
    assert rg._best_constant([old]) == {}
    both = rg._best_constant([old] + runs)["constant_plan_best"]
    assert both["successes"] == 24 and both["trials"] == 30 and both["seeds_measured"] == 3


def test_f5_frame_reaches_the_learners():
    """`--f5-frame`: the study's learners get F5 in the frame asked for, with that frame's
    parameters (set per process, as each seed's worker does in `run`); the default is the
    thesis's cartesian frame, and an unknown frame is refused by name."""
    sys.path.insert(0, str(STUDIES))
    import reach_to_grasp as rg
    from neurocausal.errors import ParameterError

    world = rg._world(None)
    stage1 = rg.rt.make_agent(world, 0, "rate", "cython")
    assert rg.F5_FRAME == "cartesian" and rg.F5_PARAMS.frame == "cartesian"
    try:
        rg.use_frame("hand")
        f5 = rg._learner(world, stage1, 0, rg.GRASP_PARAMS).f5.params
        assert f5.frame == "hand" and f5.learn_threshold == rg.F5_FRAMES["hand"].learn_threshold
        with pytest.raises(ParameterError, match="f5_frame"):
            rg.use_frame("polar")
    finally:
        rg.use_frame(rg.F5_FRAME)
    f5 = rg._learner(world, stage1, 0, rg.GRASP_PARAMS).f5.params
    assert f5.frame == "cartesian" and f5.learn_threshold == 0.2


def test_agreement_of_spiking_and_rate_trained_outcomes():
    """`_common.agreement` pools both sides over seeds, counts same outcomes placement by
    placement, and refuses outcome lists of another shape."""
    sys.path.insert(0, str(STUDIES))
    import _common

    from neurocausal.errors import ParameterError

    a = _common.agreement([[True, False], [True, True]], [[True, True], [False, True]])
    assert a["spiking_trained"]["mean"] == a["rate_trained"]["mean"] == 0.75
    assert a["difference"] == 0.0 and a["same_outcome"] == 0.5 and a["within_3_points"]
    b = _common.agreement([[True, True]], [[False, False]])
    assert b["difference"] == 1.0 and not b["within_3_points"] and b["same_outcome"] == 0.0
    assert b["difference_ci"] is None and b["equivalent_within_3_points"] is None   # one seed: no interval
    # seeds are the units: a difference of 0 made of +50 and -50 points per seed is "within 3
    # points" as a point estimate, but its interval is wide and equivalence is not shown
    assert a["difference_per_seed"] == [-0.5, 0.5]
    assert a["difference_ci"][0] < -1.0 and a["difference_ci"][1] > 1.0 and not a["equivalent_within_3_points"]
    # the same outcomes seed by seed (rates that differ between seeds): a zero-width interval
    c = _common.agreement([[True, False], [True, True], [False, False]], [[True, False], [True, True], [False, False]])
    assert c["difference_ci"] == [0.0, 0.0] and c["equivalent_within_3_points"]
    # 2 points apart on every seed: inside the margin, and equivalent; 6 apart: neither
    one = [[True] * 49 + [False]] * 3
    assert _common.agreement(one, [[True] * 48 + [False] * 2] * 3)["equivalent_within_3_points"]
    far = _common.agreement([[True] * 50] * 3, [[True] * 47 + [False] * 3] * 3)
    assert not far["within_3_points"] and not far["equivalent_within_3_points"]
    assert "t95 [" in _common.fmt_agreement(a) and "t95" not in _common.fmt_agreement(b)
    with pytest.raises(ParameterError, match="agreement"):
        _common.agreement([[True, False]], [[True]])


def test_causative_actions_parser_takes_the_training_options():
    """Issue 19 item 5: the causative study takes --train-backend and --learning-rule (its
    default training: rate, rate-outstar) and refuses a rule it does not know, naming it."""
    sys.path.insert(0, str(STUDIES))
    import _common

    import causative_actions as ca

    ap = _common.parser(ca.__doc__.split("\n")[0], world=True, train=True)
    a = ap.parse_args(["--train-backend", "spiking", "--learning-rule", "r-stdp"])
    assert (a.train_backend, a.learning_rule) == ("spiking", "r-stdp")
    d = ap.parse_args([])
    assert (d.train_backend, d.learning_rule) == (None, "rate-outstar")   # None: the study's default, rate
    out = subprocess.run([sys.executable, str(STUDIES / "causative_actions.py"), "--learning-rule", "hebb"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--learning-rule" in out.stderr and "invalid choice" in out.stderr


def test_causative_agreement_pairs_each_table_and_action():
    """`causative_actions._agreement` pairs each seed's table outcomes with its rate-trained
    twin's, one entry per region and action, pooled over seeds; none without a twin."""
    sys.path.insert(0, str(STUDIES))
    import causative_actions as ca

    def seed(spk, twin):
        return {"table_outcomes": spk, "rate_trained_twin": twin}

    s0 = seed({"restricted.squash": [True, True], "full.squash": [True, False]},
              {"restricted.squash": [True, False], "full.squash": [True, False]})
    s1 = seed({"restricted.squash": [False, True], "full.squash": [True, True]},
              {"restricted.squash": [False, True], "full.squash": [True, True]})
    m = ca._agreement([s0, s1])["agreement"]
    assert set(m) == {"restricted.squash", "full.squash"}
    r = m["restricted.squash"]
    assert r["spiking_trained"]["successes"] == 3 and r["rate_trained"]["successes"] == 2
    assert r["difference"] == pytest.approx(0.25) and r["same_outcome"] == 0.75 and not r["within_3_points"]
    assert m["full.squash"]["difference"] == 0.0 and m["full.squash"]["same_outcome"] == 1.0
    assert ca._agreement([s0, {"table_outcomes": {}, "rate_trained_twin": None}]) == {}   # a rate-trained seed
    # outcomes are recorded per test, in test order, as plain bools
    rows = {"lever": [{"success": True}, {"success": False}]}
    assert ca._outcomes("full", rows) == {"full.bend": [True, False]}


def test_causative_mode_plans_split_bends_up_from_bends_down():
    """`causative_actions._mode_plans`: a lever bent up in one pose and down in another gives
    two modes of waypoints and posture (to 0.02), each a forced plan; the grasp's components too."""
    sys.path.insert(0, str(STUDIES))
    import causative_actions as ca

    rng = np.random.default_rng(1)
    up, down = np.array([[-0.7, 0.9], [-0.1, -0.3]]), np.array([[0.5, 0.2], [0.6, 0.7]])
    rows = [{"waypoints": (up if k % 3 else down) + 0.01 * rng.standard_normal((2, 2)), "posture": -0.67 if k % 3 else 0.67}
            for k in range(30)]
    tube = [{"components": np.array([0.1, -0.2]) + 0.01 * rng.standard_normal(2)} for _ in range(10)]
    plans = ca._mode_plans({"lever": rows, "tube": tube})
    got = sorted((p["lever"] for p in plans), key=lambda p: p["posture"])
    assert np.allclose(got[0]["waypoints"], up, atol=0.02) and got[0]["posture"] == pytest.approx(-0.67)
    assert np.allclose(got[1]["waypoints"], down, atol=0.02) and got[1]["posture"] == pytest.approx(0.67)
    assert all(np.allclose(p["tube"]["components"], [0.1, -0.2], atol=0.02) for p in plans)
    assert ca._mode_plans({"lever": [{"waypoints": up, "posture": None}]})[0]["lever"]["posture"] is None
