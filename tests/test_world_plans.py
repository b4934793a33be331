"""Every affordance is physically achievable: scripted plans at sampled placements (issue 2).

Each plan runs at 24 placements sampled across the *full* workspace (seeded); the rate of
its event is printed and must be at least 90% (measured: 95-100%, see the report), and the
plan must not cause the wrong event (a causative event other than its own).
"""
import json
import os

import pytest

from neurocausal.worlds import World
from neurocausal.worlds import plans

N = 24
WRONG = {"touch": {"squash", "bend"}, "grasp": {"squash", "bend"}, "squash": {"bend"},
         "bend_down": {"squash"}, "bend_up": {"squash"}}


def _rate(plan, n, region="full"):
    kind = plans.KIND_OF_PLAN[plan]
    w = World(objects=(kind,))
    ok, wrong = 0, 0
    for i in range(n):
        w.reset(seed=1000 + i, options={"region": region})
        r = plans.run_plan(w, plan, kind)
        kinds = r.kinds(kind)
        if plan == "grasp":
            ok += r.outcome.name == "STABLE_GRASP"
        elif plan == "touch":
            ok += any(e.by_hand for e in r.events if e.object == kind)  # not an arm link's hit
        elif plan == "squash":
            ok += "squash" in kinds
        else:
            want = -1.0 if plan == "bend_down" else 1.0
            ok += any(e.kind == "bend" and e.value == want for e in r.events)
        wrong += bool(kinds & WRONG[plan])
    return ok / n, wrong


@pytest.mark.parametrize("plan", plans.PLANS)
def test_plan_triggers_its_event_across_the_workspace(plan):
    rate, wrong = _rate(plan, N)
    print(f"{plan}: {rate:.0%} of {N} placements, wrong events {wrong}")
    assert rate >= 0.9
    assert wrong == 0


@pytest.mark.slow
@pytest.mark.parametrize("plan", plans.PLANS)
def test_plan_rates_200_placements(plan):
    rate, wrong = _rate(plan, 200)
    print(f"{plan}: {rate:.1%} of 200 placements, wrong events {wrong}")
    assert rate >= 0.9 and wrong == 0


@pytest.mark.parametrize("kind", ["squashable", "lever"])
def test_light_touch_does_not_squash_or_bend(kind):
    # 20 placements; besides no event, a margin: the plates stay above 70% of the squash
    # threshold's compression and the lever below 75% of the bend angle (measured: 51% and 67%;
    # the lever's spring is soft so a 6 N push bends it, and the touch freezes one control
    # step after contact).
    w = World(objects=(kind,))
    worst, touched = 0.0, 0
    for i in range(20):
        w.reset(seed=2000 + i)
        r = plans.touch(w, kind, hold=1.0)
        touched += any(e.by_hand for e in r.events if e.object == kind)
        assert not r.kinds(kind) & {"squash", "bend"}
        o = w.objects[kind]
        if kind == "squashable":
            frac = (o.cfg.gap - o.min_gap) / (o.cfg.gap - o.threshold)
        else:
            frac = o.max_abs_angle / o.cfg.bend_angle
        worst = max(worst, frac)
    print(f"light touch on {kind}: touched {touched}/20, worst {worst:.0%} of the way to the event")
    assert touched >= 18
    assert worst < (0.7 if kind == "squashable" else 0.75)


def test_distractor_events_are_attributed_to_the_right_object():
    w = World(objects=("squashable", "lever"))
    w.reset(seed=5)
    r = plans.squash(w, "squashable")
    assert any(e.kind == "squash" and e.object == "squashable" for e in r.events)
    assert not any(e.object == "lever" and e.kind == "bend" for e in r.events)


def test_demo_writes_gifs_and_summary(tmp_path):
    from neurocausal.worlds.demo import run_demo

    out = run_demo(str(tmp_path), seed=0, animate=True, trials_per_plan=1)
    json.dumps(out)
    assert len(out["gifs"]) == len(plans.PLANS)
    for p in out["gifs"]:
        assert os.path.getsize(p) > 1000
        with open(p, "rb") as f:
            assert f.read(6) in (b"GIF87a", b"GIF89a")
    assert os.path.exists(tmp_path / "summary.json")
    assert out["success_rate"] >= 0.8
    assert not [f for f in os.listdir(tmp_path) if f.startswith("tmp")]  # atomic writes
