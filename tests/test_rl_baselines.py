"""studies/rl_baselines.py (issue 21): the bookkeeping without stable-baselines3, the
one-goal formulation of `ReachEnv` on gymnasium alone, and a --quick smoke run that needs the
``[baselines]`` extra (skipped cleanly when stable-baselines3 or torch is missing)."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

STUDIES = pathlib.Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))
import rl_baselines as rl  # noqa: E402  (imports neither stable-baselines3 nor torch)


def test_study_module_does_not_import_sb3():
    # the package and the study's module import without the extra; only run_baseline needs it
    out = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r); import rl_baselines; "
                          "print('stable_baselines3' in sys.modules, 'torch' in sys.modules)" % str(STUDIES)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["False", "False"]


def test_checkpoints_are_a_log_grid_ending_at_the_budget():
    assert rl.checkpoints(50_000)[:8] == [50, 70, 100, 150, 200, 300, 500, 700]
    assert rl.checkpoints(50_000)[-3:] == [20_000, 30_000, 50_000]
    assert rl.checkpoints(2500) == [50, 70, 100, 150, 200, 300, 500, 700, 1000, 1500, 2000, 2500]
    assert rl.checkpoints(10) == [10]


def _curve(rates, n=10, start=50):
    c = rl._new_curve()
    for i, p in enumerate(rates):
        rl._curve_point(c, start * 2 ** i, start * 2 ** i, int(round(p * n)), n, float(i))
    return c


def test_pooled_curve_carries_a_seed_that_reached_the_target_and_stops_at_one_that_ran_out():
    done = _curve([0.5, 1.0])          # reached 95 % at its 2nd checkpoint: stands there
    going = _curve([0.2, 0.6, 0.9])
    pc = rl.pooled_curve([done, going])
    assert pc["attempts"] == [50, 100, 200]
    assert pc["successes"] == [5 + 2, 10 + 6, 10 + 9] and pc["trials"] == [20, 20, 20]
    assert pc["wilson_low"][2] < pc["success_rate"][2] < pc["wilson_high"][2]
    short = _curve([0.1])              # out of budget below the target: the pooled curve ends
    assert rl.pooled_curve([short, going])["attempts"] == [50]


def test_summary_reports_attempts_to_95_or_null():
    per_seed = [{"tasks": {"touch": {"methods": {"neurocausal": {"curve": _curve([0.5, 1.0]), "wall_s": 1.0}}}}},
                {"tasks": {"touch": {"methods": {"neurocausal": {"curve": _curve([0.9, 0.95]), "wall_s": 3.0}}}}}]
    m = rl.summarise(per_seed, ["touch"], ["neurocausal"])["touch"]["neurocausal"]
    assert m["attempts_to_95"] == 100 and m["steps_to_95"] == 100 and m["wall_s"] == 2.0
    assert m["attempts_to_95_per_seed"] == [100, 100]
    per_seed[1]["tasks"]["touch"]["methods"]["neurocausal"]["curve"] = _curve([0.9, 0.5])
    assert rl.summarise(per_seed, ["touch"], ["neurocausal"])["touch"]["neurocausal"]["attempts_to_95"] is None


def test_one_goal_held_2_s_touches_where_a_0_1_s_goal_does_not():
    """The one-goal formulation is feasible: a goal onto the tube (analytic IK, an oracle used
    only here) held for GOAL_CONTROL_STEPS touches at every placement tried, while held for
    one closed-loop step (0.1 s) the movement has not finished (measured: 10/10 vs 1/10)."""
    pytest.importorskip("gymnasium")
    from neurocausal.training import sample_placements
    from neurocausal.worlds import inverse_any

    placements = sample_placements(10, 0)
    counts = {}
    for steps in (rl.GOAL_CONTROL_STEPS, 5):
        from neurocausal.worlds.gym import ReachEnv

        env = ReachEnv(objects=("tube",), task="touch", max_steps=1, control_steps=steps)
        n = 0
        for i, p in enumerate(placements):
            env.reset(seed=rl.TEST_SEED_BASE + i, options={"placements": {"tube": (p["x"], p["y"])}})
            _, r, _, _, info = env.step(np.asarray(inverse_any((p["x"], p["y"])), dtype=np.float32))
            n += info["is_success"]
        counts[steps] = n
    assert counts[rl.GOAL_CONTROL_STEPS] == len(placements)
    assert counts[5] <= len(placements) // 2


def test_one_attempt_ends_in_a_termination_and_actions_are_rescaled():
    pytest.importorskip("gymnasium")
    env = rl.make_env("touch", "goal")
    obs, _ = env.reset(seed=0)
    assert env.action_space.low.tolist() == [-1.0, -1.0] and env.action_space.high.tolist() == [1.0, 1.0]
    assert env.action_space.dtype == np.float32
    obs2, r, te, tr, info = env.step(np.zeros(2, dtype=np.float32))
    assert te and not tr and r in (0.0, 1.0) and "is_success" in info
    closed = rl.make_env("grasp", "closed")
    closed.reset(seed=0)
    _, _, te, tr, _ = closed.step(np.zeros(2, dtype=np.float32))
    assert not tr  # the closed loop runs 40 steps


def test_refuses_bad_arguments(tmp_path):
    from neurocausal.errors import ParameterError

    with pytest.raises(ParameterError):
        rl._parse_list("touch,squash", rl.TASKS, "--tasks")
    with pytest.raises(ParameterError):
        rl.sb3_kwargs("sac_goal", "no_such_variant")
    with pytest.raises(ParameterError):
        rl.tune([100], ["touch"], ["sac_goal"], {"quick": True, "budget": None, "budget_closed": None}, tmp_path)


def test_quick_smoke_run(tmp_path):
    """--quick end to end (about a minute on one thread): JSON with measured[task][method]
    and the promised keys, one figure per task."""
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("torch")
    out = subprocess.run([sys.executable, str(STUDIES / "rl_baselines.py"), "--quick", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=240, env={**__import__("os").environ,
                                                                           "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr[-3000:]
    rec = json.loads((tmp_path / "rl_baselines.json").read_text())
    assert rec["config"]["neurocausal_backend"] == "rate" and rec["seeds"] == [100]
    for task in rl.TASKS:
        assert (tmp_path / f"rl_baselines_{task}.png").exists()
        for m in rl.METHODS:
            d = rec["measured"][task][m]
            for key in ("attempts", "success_rate", "wilson_low", "wilson_high", "attempts_to_95", "steps_to_95",
                        "wall_s"):
                assert key in d, (task, m, key)
            assert len(d["attempts"]) == len(d["success_rate"]) >= 1
            assert all(lo <= p <= hi for lo, p, hi in zip(d["wilson_low"], d["success_rate"], d["wilson_high"]))


def test_pooled_curve_pools_by_attempt_count_when_the_seeds_grids_differ():
    # neurocausal grasp: each seed's grid starts where its stage 1 ended
    a, b = rl._new_curve(), rl._new_curve()
    for x, p in ((664, 0.2), (1000, 0.7), (2164, 0.9)):
        rl._curve_point(a, x, x, int(10 * p), 10, 0.0)
    for x, p in ((900, 0.1), (2000, 0.8), (2400, 0.9)):
        rl._curve_point(b, x, x, int(10 * p), 10, 0.0)
    pc = rl.pooled_curve([a, b])
    assert pc["attempts"] == [900, 1000, 2000, 2164]   # starts when both have a test, ends at a's budget
    assert pc["successes"] == [2 + 1, 7 + 1, 7 + 8, 9 + 8]
    f = rl.final_pooled([a, b])
    assert f["successes"] == 18 and f["trials"] == 20 and f["attempts"] == [2164, 2400]
