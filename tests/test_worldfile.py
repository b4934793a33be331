"""The world as a file and objects that vary per placement (issue 18 items 1-2):
`neurocausal world --json`, ``--world FILE.json`` (bad keys and values: exit 2, one line),
the saved agent's world record, and `ObjectVariation` draws within their ranges."""
import json
import math

import numpy as np
import pytest

from neurocausal.agentfile import load_agent, read_agent_file
from neurocausal.errors import ParameterError
from neurocausal.worlds import World, WorldConfig
from neurocausal.worlds.objects import VARIED, ObjectVariation
from neurocausal.worlds.worldfile import world_differences, world_from_dict, world_to_dict

from test_cli import assert_clean_error, nc

LONG = {"arm": {"upper_length": 0.345, "fore_length": 0.2875}}   # links 15 % longer


def test_the_world_file_names_the_issue_keys_in_metres_and_round_trips():
    d = world_to_dict()
    assert d["arm"]["upper_length"] == 0.30 and d["arm"]["fore_length"] == 0.25
    assert d["tube"]["radius"] == 0.02
    assert d["squashable"]["width"] == pytest.approx(0.09) and d["squashable"]["height"] == pytest.approx(0.055)
    assert d["lever"]["length"] == 0.12
    assert world_from_dict(d) == WorldConfig()
    c = world_from_dict({**LONG, "squashable": {"height": 0.066}, "variation": {"tube_radius": 0.3}})
    assert c.arm.geometry.upper_length == 0.345 and c.arm.geometry.fore_length == 0.2875
    # the height scales the gap and the plates together
    assert c.squashable.gap + c.squashable.thickness == pytest.approx(0.066)
    assert c.squashable.gap / c.squashable.thickness == pytest.approx(4.5)
    assert world_from_dict(world_to_dict(c)) == c
    assert world_differences(None, world_to_dict(c)) == ["arm.fore_length", "arm.upper_length", "squashable.height",
                                                        "variation.tube_radius"]


@pytest.mark.parametrize("d, needle", [
    ({"arm": {"upper_lenght": 0.3}}, "world.arm.upper_lenght"),
    ({"hand": {}}, "world.hand"),
    ({"arm": {"upper_length": -0.3}}, "world.arm.upper_length: must be a finite number > 0"),
    ({"arm": {"upper_length": "long"}}, "world.arm.upper_length: must be a finite number"),
    ({"arm": {"elbow_limits": [0.1]}}, "world.arm.elbow_limits: must be a [low, high] pair"),
    ({"arm": {"elbow_limits": [0.1, 0.5]}}, "q0"),                  # the rest posture falls outside
    ({"variation": {"tube_radius": 0.9}}, "world.variation.tube_radius: must be a finite number in [0.0, 0.6]"),
    ({"workspace": {"restricted_r": [0.2, 0.4]}}, "world.workspace.restricted_r: must be a (low, high) pair with 0.34"),
    ({"workspace": {"r_min": 0.5}}, "world.workspace.r_min: must be a value the world accepts"),   # above r_max
    ({"workspace": {"r_max": [0.4, 0.5]}}, "world.workspace.r_max: must be a finite number"),
    ([], "world: must be a JSON object"),
])
def test_bad_world_dicts_name_the_key(d, needle):
    with pytest.raises(ParameterError) as err:
        world_from_dict(d)
    assert needle in str(err.value)


LONG_WORKSPACE = {"r_min": 0.391, "r_max": 0.5405, "restricted_r": [0.414, 0.5405]}   # the default's, x 1.15


def test_the_workspace_section_moves_the_whole_annulus_and_placements_follow_it():
    c = world_from_dict({**LONG, "workspace": LONG_WORKSPACE})   # r_min above the default r_max: set together
    assert (c.workspace.r_min, c.workspace.r_max, c.workspace.restricted_r) == (0.391, 0.5405, (0.414, 0.5405))
    assert world_from_dict(world_to_dict(c)) == c
    assert world_differences(None, world_to_dict(c))[-3:] == ["workspace.r_max", "workspace.r_min",
                                                             "workspace.restricted_r"]
    w = World(objects=("tube",), config=c)
    rng = np.random.default_rng(0)
    for region, (lo, hi) in (("full", (0.391, 0.5405)), ("restricted", (0.414, 0.5405))):
        r = [math.hypot(*w.sample_placement(rng, region, "tube")) for _ in range(50)]
        assert lo <= min(r) and max(r) <= hi and max(r) > 0.47   # beyond the default workspace


def test_a_longer_upper_arm_sweeps_through_objects_that_the_default_workspace_places_near_it():
    """Why a longer arm needs its own workspace: the scripted squash (elbow up, folded by the
    face) swings the upper arm through the workspace's angles. The default upper arm (0.30 m,
    radius 0.02 m) ends inside r_min 0.34 m; one 15 % longer (0.345 m) reaches an object at
    0.39 m, and not one at 0.44 m."""
    from neurocausal.worlds import plans

    def arm_touched(d, r):
        w = World(objects=("squashable",), config=world_from_dict(d))
        w.reset(seed=1, options={"placements": {"squashable": (r * math.cos(0.15), r * math.sin(0.15))}})
        res = plans.run_plan(w, "squash", "squashable")
        assert "squash" in res.kinds("squashable")
        return any(e.part == "arm" for e in res.events)

    assert not arm_touched({}, 0.39)
    assert arm_touched(LONG, 0.39)
    assert not arm_touched(LONG, 0.44)


def test_objects_vary_per_placement_within_their_ranges_and_fixed_worlds_draw_nothing():
    fixed = World(objects=("tube", "squashable", "lever"))
    _, info = fixed.reset(seed=3)
    again = World(objects=("tube", "squashable", "lever"), config=WorldConfig(variation=ObjectVariation()))
    assert again.reset(seed=3)[1]["placements"] == info["placements"]    # no variation: the same stream
    assert info["objects"]["tube"] == {"radius": 0.02}
    w = World(objects=("tube", "squashable", "lever"), config=WorldConfig(variation=VARIED))
    dims = [w.reset(seed=s)[1]["objects"] for s in range(40)]
    r = np.array([d["tube"]["radius"] for d in dims])
    width = np.array([d["squashable"]["width"] for d in dims])
    rest = np.array([d["lever"]["rest_angle"] for d in dims])
    assert r.min() >= 0.014 - 1e-12 and r.max() <= 0.026 + 1e-12 and r.std() > 0.002    # +-30 %
    assert width.min() >= 0.0675 - 1e-12 and width.max() <= 0.1125 + 1e-12              # +-25 %
    tilt = np.array([d["squashable"]["tilt"] for d in dims])
    assert np.abs(rest).max() <= math.radians(40) + 1e-12 and rest.std() > 0.1
    assert np.abs(tilt).max() <= math.radians(40) + 1e-12 and tilt.std() > 0.1
    # the built objects are the drawn ones
    assert w.objects["tube"].cfg.radius == dims[-1]["tube"]["radius"]


def test_a_lever_at_rest_angle_stays_there_and_bends_count_from_it():
    cfg = WorldConfig(lever=WorldConfig().lever.__class__(rest_angle=0.25))
    w = World(objects=("lever",), config=cfg)
    w.reset(seed=0)
    w.run(1.0)
    assert abs(w.objects["lever"].angle()) < 0.02                       # deflection from its rest pose
    assert not [e for e in w.events if e.kind == "bend"]
    end, pivot = w.objects["lever"].end(), w.placements["lever"]
    assert end[1] < pivot[1] - 0.02                                      # + rest: its end down


def test_a_lever_mounted_the_other_way_points_away_and_the_eye_can_tell():
    from neurocausal.worlds.objects import LeverConfig

    seen, rods = {}, {}
    for side in (1, -1):
        w = World(objects=("lever",), config=WorldConfig(lever=LeverConfig(side=side)))
        w.reset(seed=0)
        w.run(0.5)
        lever = w.objects["lever"]
        assert np.sign(lever.end()[0] - lever.pivot[0]) == -side          # toward the body, or away
        rods[side] = sorted([float(lever.end()[0]), float(lever.pivot[0])])
        w.poke("lever", direction=-1.0)
        w.run(0.5)
        assert [e.value for e in w.events if e.kind == "bend"] == [-1.0]    # pushed down: a bend down
        seen[side] = w.percept("lever").skew
    assert seen[1] < -0.3 and seen[-1] > 0.3          # the thin end on the other side of the bulk
    # the rod stays where it was (its far end within reach), the pivot moves to the other end
    assert np.allclose(rods[1], rods[-1], atol=0.005), rods
    flips = World(objects=("lever",), config=WorldConfig(variation=ObjectVariation(lever_flip=0.5)))
    sides = [flips.reset(seed=s)[1]["objects"]["lever"]["side"] for s in range(30)]
    assert set(sides) == {1, -1}
    with pytest.raises(ParameterError, match="LeverConfig.side"):
        LeverConfig(side=0)


def test_world_command_prints_the_format_that_world_reads(tmp_path):
    out = nc("world", "--json")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d == world_to_dict()
    f = tmp_path / "long.json"
    f.write_text(json.dumps(LONG))
    out = nc("world", "--world", f, "--json")
    assert json.loads(out.stdout)["arm"]["upper_length"] == 0.345
    bad = tmp_path / "bad.json"
    bad.write_text('{"arm": {"upper_length": 0}}')
    for cmd in (("world", "--world", bad), ("workspace", "--world", bad, "--sample", "2"),
                ("train", "--stage", "touch", "--backend", "rate", "--world", bad, "--out", tmp_path / "x.npz")):
        assert_clean_error(nc(*cmd), 2, "bad.json.arm.upper_length")
    bad.write_text("{not json")
    assert_clean_error(nc("world", "--world", bad), 2, "--world", "readable JSON")


def test_an_agent_trained_in_a_world_records_it_and_is_tested_there(tmp_path):
    f = tmp_path / "long.json"
    f.write_text(json.dumps(LONG))
    a = tmp_path / "long.npz"
    out = nc("train", "--stage", "touch", "--seed", "1", "--backend", "rate", "--touch-events", "2", "--world", f,
             "--out", a)
    assert out.returncode == 0, out.stderr
    meta, _ = read_agent_file(a)
    assert meta["world_config"]["arm"]["upper_length"] == 0.345
    assert np.allclose(meta["joint_limits"], World(config=world_from_dict(LONG)).geometry.limits)
    assert load_agent(a).world_config == world_to_dict(world_from_dict(LONG))
    js = tmp_path / "e.json"
    out = nc("evaluate", a, "--task", "touch", "--trials", "2", "--json", js)
    assert out.returncode == 0, out.stderr
    rec = json.loads(js.read_text())
    assert rec["world"]["arm"]["upper_length"] == 0.345 == rec["trained_world"]["arm"]["upper_length"]
    # continuing it in another world is refused, naming the keys that differ
    f2 = tmp_path / "default.json"
    f2.write_text("{}")
    out = nc("train", "--stage", "touch", "--from", a, "--touch-events", "3", "--world", f2, "--out", tmp_path / "b.npz")
    assert_clean_error(out, 2, "arm.fore_length", "evaluate --world")


def test_a_lever_with_a_stop_bends_one_way_only_and_the_eye_sees_the_stop():
    """`LeverConfig.stop` (issue 18: bending up and bending down become different plans): the
    stop holds the rod on its side, the other way bends as before, and the stop block makes
    the percept's ``skew_across`` say which side it stands on, whatever the rest angle."""
    from neurocausal.worlds.objects import LeverConfig

    for side in (1, -1):
        for rest in (-0.6, 0.0, 0.6):
            for stop in (1, -1):
                w = World(objects=("lever",), config=WorldConfig(lever=LeverConfig(side=side, stop=stop, rest_angle=rest)))
                w.reset(seed=0)
                w.run(0.1)
                across = w.percept("lever").skew_across
                assert np.sign(across) == -stop and abs(across) > 0.1, (side, rest, stop, across)
                bends = {}
                for d in (-1.0, 1.0):
                    w.reset(seed=0)
                    w.run(0.1)
                    w.poke("lever", direction=d, impulse=0.1)   # 0.1 N s bends a free lever either way
                    w.run(0.5)
                    bends[d] = [e.value for e in w.events if e.kind == "bend"]
                free = 1.0 if stop == 1 else -1.0               # a stop under the rod: only up
                assert bends[free] == [free] and bends[-free] == [], (side, rest, stop, bends)
    stops = World(objects=("lever",), config=WorldConfig(variation=ObjectVariation(lever_stop=1.0)))
    drawn = [stops.reset(seed=s)[1]["objects"]["lever"]["stop"] for s in range(30)]
    assert set(drawn) == {1, -1}
    with pytest.raises(ParameterError, match="LeverConfig.stop"):
        LeverConfig(stop=2)
