"""The command line in subprocesses (issue 8): exit codes, outputs, one-line errors on bad
arguments and bad files, both stages (touch, grasp) trained and evaluated, and continuing
from a saved agent equal to one long run (rate realisation: deterministic, so exact
equality). Killing a run and resuming it: ``tests/test_resume.py``."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from neurocausal.agentfile import load_agent, load_learner, read_agent_file
from neurocausal.training import make_touch_agent, touch_world, train_touch


def nc(*args, cwd=None, env=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "neurocausal", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=timeout)


def evaluate_json(path, task, trials, js, says):
    """``neurocausal evaluate path --task task --trials N --json js``: it succeeds, prints
    ``says``, and its JSON counts ``trials`` placements whose successes make its rate."""
    out = nc("evaluate", path, "--task", task, "--trials", trials, "--json", js)
    assert out.returncode == 0, out.stderr
    assert says in out.stdout
    rec = json.loads(js.read_text())
    assert rec["task"] == task and rec["trials"] == trials and len(rec["per_placement"]) == trials
    assert rec["success_rate"] == sum(p["success"] for p in rec["per_placement"]) / trials
    return rec


def assert_clean_error(out, code=2, *needles):
    """Exit ``code``, one line on stderr naming the problem, no traceback."""
    assert out.returncode == code, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.fixture(scope="module")
def agent_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    out = nc("train", "--stage", "touch", "--seed", "1", "--backend", "rate", "--touch-events", "3",
             "--out", d / "agent.npz")
    assert out.returncode == 0, out.stderr
    assert "touch: 3 touch events" in out.stdout and "rate" in out.stdout
    assert not (d / "agent.ckpt.npz").exists()          # removed once the run finished
    return d / "agent.npz"


def test_help_reads_well():
    out = nc("--help")
    assert out.returncode == 0
    for cmd in ("demo", "train", "evaluate", "workspace", "study", "exit codes"):
        assert cmd in out.stdout
    out = nc("train", "--help")
    assert out.returncode == 0 and "--touch-events" in out.stdout and "--checkpoint-every" in out.stdout
    assert "--resume" in out.stdout and "--attempts" in out.stdout and "grasp" in out.stdout
    out = nc("evaluate", "--help")
    assert out.returncode == 0 and "--placements" in out.stdout and '"object"' in out.stdout


def test_bad_arguments():
    assert nc().returncode == 2                                         # no command
    assert nc("train", "--out", "x.npz").returncode == 2                # no --stage
    assert nc("train", "--stage", "reach", "--out", "x.npz").returncode == 2
    assert "default 200" in nc("train", "--help").stdout      # --touch-events: the thesis's 200
    assert_clean_error(nc("train", "--stage", "touch", "--backend", "rate", "--touch-events", "0", "--out", "x.npz"),
                       2, "--touch-events", "got 0")


def test_stages_and_tasks_not_yet_available(tmp_path, monkeypatch, capsys):
    """Every stage and task is wired now; one that is not (``None``) exits 3 with one line
    (checked in process, with the registry patched)."""
    from neurocausal import cli

    assert all(v is not None for v in (*cli.TRAIN_STAGES.values(), *cli.EVAL_TASKS.values()))
    monkeypatch.setitem(cli.TRAIN_STAGES, "causative", None)
    monkeypatch.setitem(cli.EVAL_TASKS, "bend", None)
    assert cli.main(["train", "--stage", "causative", "--out", str(tmp_path / "x.npz")]) == cli.EXIT_NOT_AVAILABLE
    assert cli.main(["evaluate", str(tmp_path / "x.npz"), "--task", "bend"]) == cli.EXIT_NOT_AVAILABLE
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("not available yet" in line for line in err)
    assert "'causative'" in err[0] and "'bend'" in err[1]


@pytest.fixture(scope="module")
def grasp_file(agent_file):
    out = agent_file.with_name("grasp.npz")
    res = nc("train", "--stage", "grasp", "--from", agent_file, "--attempts", "60", "--out", out)
    assert res.returncode == 0, res.stderr
    assert "grasp:" in res.stdout and "in 60 attempts" in res.stdout
    return out


def test_train_grasp_from_a_touch_agent(grasp_file, agent_file):
    """The saved learner is a format-2 file that carries the stage-1 agent and F5; continuing
    it with --from to 90 attempts equals 90 attempts in one go."""
    meta, _ = read_agent_file(grasp_file)
    assert meta["format_version"] == 2 and meta["kind"] == "grasp_learner" and meta["stages"] == ["touch", "grasp"]
    learner = load_learner(grasp_file)
    assert learner.attempts == 60 and learner.agent.touch_events == 3
    more = grasp_file.with_name("grasp90.npz")
    res = nc("train", "--stage", "grasp", "--from", grasp_file, "--attempts", "90", "--out", more,
             "--checkpoint-every", "0")
    assert res.returncode == 0, res.stderr
    once = grasp_file.with_name("grasp90b.npz")
    assert nc("train", "--stage", "grasp", "--from", agent_file, "--attempts", "90", "--out", once).returncode == 0
    a, b = load_learner(more), load_learner(once)
    assert a.attempts == b.attempts == 90 and a.log == b.log and np.array_equal(a.critic.v, b.critic.v)
    assert all(np.array_equal(x.weights, y.weights) for x, y in zip(a.f5.maps, b.f5.maps))


def test_train_grasp_bad_arguments(agent_file, tmp_path):
    assert_clean_error(nc("train", "--stage", "grasp", "--out", tmp_path / "g.npz"), 2, "--from")
    assert_clean_error(nc("train", "--stage", "grasp", "--from", agent_file, "--touch-events", "5",
                          "--out", tmp_path / "g.npz"), 2, "--touch-events")
    assert_clean_error(nc("train", "--stage", "grasp", "--from", agent_file, "--attempts", "0",
                          "--out", tmp_path / "g.npz"), 2, "--attempts")
    assert_clean_error(nc("train", "--stage", "touch", "--touch-events", "3", "--attempts", "5",
                          "--out", tmp_path / "g.npz"), 2, "--attempts")


def test_train_learning_rule_defaults_to_the_realisation_s_own():
    """Issue 19, item 5: ``train --backend spiking`` learns by R-STDP unless told otherwise;
    ``--backend rate`` keeps the rate outstar; an explicit rule always wins."""
    import argparse

    from neurocausal.cli_train import _rule_for

    assert _rule_for(argparse.Namespace(learning_rule=None), "spiking") == "r-stdp"
    assert _rule_for(argparse.Namespace(learning_rule=None), "rate") == "rate-outstar"
    assert _rule_for(argparse.Namespace(learning_rule="rate-outstar"), "spiking") == "rate-outstar"
    assert "default with --backend spiking" in " ".join(nc("train", "--help").stdout.split())


def test_train_learning_rule_r_stdp_is_saved_and_refused_for_a_learner_that_has_one(grasp_file, agent_file,
                                                                                     tmp_path):
    """``--learning-rule r-stdp`` (issue 19, item 5): a new touch agent's F2/F4 and a new grasp
    learner's F5 learn by R-STDP (here its mean field: rate), and the saved files say so; a
    grasp learner given with --from keeps its rule (exit 2, one line)."""
    out = nc("train", "--stage", "touch", "--seed", "2", "--backend", "rate", "--touch-events", "2",
             "--learning-rule", "r-stdp", "--out", tmp_path / "a.npz")
    assert out.returncode == 0, out.stderr
    assert load_agent(tmp_path / "a.npz").brain.f2f4.params.learning_rule == "r-stdp"
    out = nc("train", "--stage", "grasp", "--from", agent_file, "--attempts", "5", "--learning-rule", "r-stdp",
             "--out", tmp_path / "g.npz")
    assert out.returncode == 0, out.stderr
    g = load_learner(tmp_path / "g.npz")
    assert g.f5.params.learning_rule == "r-stdp" and g.f5.plasticity is not None
    assert g.agent.brain.f2f4.params.learning_rule == "rate-outstar"
    assert_clean_error(nc("train", "--stage", "grasp", "--from", grasp_file, "--attempts", "70", "--learning-rule",
                          "r-stdp", "--out", tmp_path / "g2.npz"), 2, "--learning-rule")


def test_evaluate_grasp(grasp_file, agent_file, tmp_path):
    js = tmp_path / "grasp.json"
    rec = evaluate_json(grasp_file, "grasp", 3, js, "stable grasps")
    assert {"object", "x", "y", "success", "outcome"} <= set(rec["per_placement"][0])
    assert sum(rec["outcomes"].values()) == 3
    ws = json.loads(nc("workspace", "--json").stdout)
    c = np.mean(ws["restricted"], axis=0)
    f = tmp_path / "p.json"
    f.write_text(json.dumps([{"object": "tube", "x": float(c[0]), "y": float(c[1])}]))
    out = nc("evaluate", grasp_file, "--task", "grasp", "--placements", f, "--json", js)
    assert out.returncode == 0, out.stderr
    assert json.loads(js.read_text())["per_placement"][0]["x"] == pytest.approx(c[0])
    f.write_text(json.dumps([{"object": "lever", "x": float(c[0]), "y": float(c[1])}]))
    assert_clean_error(nc("evaluate", grasp_file, "--task", "grasp", "--placements", f), 2, "object", "tube")
    assert_clean_error(nc("evaluate", agent_file, "--task", "grasp"), 2, "stage-1 agent")
    # a stage-2 file still holds its reach: the touch task runs on it
    assert nc("evaluate", grasp_file, "--task", "touch", "--trials", "2").returncode == 0


def test_evaluate_sampled_with_json(agent_file, tmp_path):
    js = tmp_path / "touch.json"
    rec = evaluate_json(agent_file, "touch", 4, js, "successes")
    assert 0.0 <= rec["success_rate"] <= 1.0
    assert {"object", "x", "y", "success", "miss_distance_m", "outcome"} <= set(rec["per_placement"][0])
    assert rec["placements"] == {"sampled": "full", "seed": 1}


def test_evaluate_placements_file(agent_file, tmp_path):
    ws = json.loads(nc("workspace", "--json").stdout)
    inside = np.mean(ws["restricted"], axis=0)           # the restricted area is convex enough
    pl = [{"object": k, "x": float(inside[0]), "y": float(inside[1])} for k in ("tube", "squashable", "lever")]
    f = tmp_path / "p.json"
    f.write_text(json.dumps(pl))
    js = tmp_path / "out.json"
    out = nc("evaluate", agent_file, "--task", "touch", "--placements", f, "--json", js)
    assert out.returncode == 0, out.stderr
    rec = json.loads(js.read_text())
    assert rec["trials"] == 3 and [p["object"] for p in rec["per_placement"]] == ["tube", "squashable", "lever"]
    assert rec["per_placement"][0]["x"] == pytest.approx(inside[0])
    assert_clean_error(nc("evaluate", agent_file, "--task", "touch", "--placements", f, "--trials", "3"), 2, "--trials")


@pytest.mark.parametrize("content, needle", [
    ('[{"object": "cube", "x": 0.35, "y": 0.1}]', "object"),
    ('[{"object": "tube", "x": "far", "y": 0.1}]', "[0].x"),
    ('[{"object": "tube", "x": 0.35, "y": true}]', "[0].y"),
    ('[{"object": "tube", "x": 0.35, "y": 0.1}, {"object": "tube", "x": 2.0, "y": 0.0}]', "[1]: must be inside the full workspace"),
    ('[{"object": "tube", "x": 0.35', "not valid JSON"),
    ('{"object": "tube", "x": 0.35, "y": 0.1}', "list"),
    ('[]', "non-empty"),
])
def test_bad_placements_files(agent_file, tmp_path, content, needle):
    f = tmp_path / "bad.json"
    f.write_text(content)
    assert_clean_error(nc("evaluate", agent_file, "--task", "touch", "--placements", f), 2, needle)


def test_bad_agent_files(agent_file, tmp_path):
    data = agent_file.read_bytes()
    (tmp_path / "trunc.npz").write_bytes(data[: len(data) // 2])
    assert_clean_error(nc("evaluate", tmp_path / "trunc.npz", "--task", "touch"), 2, "corrupted or truncated")
    (tmp_path / "junk.npz").write_text("not an agent")
    assert_clean_error(nc("evaluate", tmp_path / "junk.npz", "--task", "touch"), 2, "junk.npz")
    assert_clean_error(nc("evaluate", tmp_path / "none.npz", "--task", "touch"), 2, "no such agent file")
    assert_clean_error(nc("train", "--stage", "touch", "--touch-events", "4", "--from", tmp_path / "trunc.npz",
                          "--out", tmp_path / "x.npz"), 2, "corrupted or truncated")


def test_workspace():
    out = nc("workspace", "--json")
    assert out.returncode == 0
    ws = json.loads(out.stdout)
    assert set(ws) == {"full", "restricted"}
    for poly in ws.values():
        a = np.asarray(poly)
        assert a.ndim == 2 and a.shape[1] == 2 and len(a) >= 3 and np.all(np.isfinite(a))
    assert nc("workspace").returncode == 0


def test_study_command(tmp_path):
    out = nc("study")
    assert out.returncode == 0 and "reach_to_touch" in out.stdout
    assert_clean_error(nc("study", "no_such_study"), 2, "unknown study", "reach_to_touch")
    assert_clean_error(nc("study", "reach_to_touch", "--seeds", "0", "--out", tmp_path), 2, "--seeds")
    out = nc("study", "reach_to_touch", "--help")
    assert out.returncode == 0 and "--quick" in out.stdout
    env = dict(os.environ, NEUROCAUSAL_STUDIES=str(tmp_path / "nowhere"))
    assert_clean_error(nc("study", "reach_to_touch", env=env), 2, "studies/ folder was not found")


def test_continue_from_a_saved_agent_equals_one_long_run(agent_file, tmp_path):
    """3 touches, saved, then --from to 5 == 5 touches in one go (same world seeds per attempt)."""
    out = nc("train", "--stage", "touch", "--touch-events", "5", "--from", agent_file, "--out", tmp_path / "b.npz",
             "--checkpoint-every", "0")
    assert out.returncode == 0, out.stderr
    world = touch_world()
    ref = make_touch_agent(1, "rate", "cython", joint_limits=world.geometry.limits)
    train_touch(ref, touch_events=5, world=world)
    b = load_agent(tmp_path / "b.npz")
    assert b.attempts == ref.attempts and np.array_equal(b.brain.f2f4.weights, ref.brain.f2f4.weights)
    assert_clean_error(nc("train", "--stage", "touch", "--touch-events", "5", "--from", agent_file, "--rpe", "signed",
                          "--out", tmp_path / "c.npz"), 2, "--rpe")


def test_demo_runs_the_main_job_small(tmp_path):
    """The README's main job, made small: the whole curriculum (touch, grasp, causative) with
    tiny budgets, rate test trials, no GIFs; every stage reports and saves its agent."""
    out = subprocess.run([sys.executable, "-m", "neurocausal", "demo", "--out", str(tmp_path), "--touch-events", "20",
                          "--grasp-attempts", "20", "--causative-attempts", "20", "--trials", "4",
                          "--effect-trials", "2", "--backend", "rate", "--no-animation"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "thesis" in out.stdout and "touch test success" in out.stdout and "squash" in out.stdout
    rec = json.loads((tmp_path / "demo.json").read_text())
    assert rec["stage1"]["touch_events"] == 20 and rec["stage1"]["test_trials"] == 4
    assert 0.0 <= rec["stage1"]["test_success_rate"] <= 1.0
    assert rec["stage2"]["attempts"] == 20 and rec["stage2"]["test"]["trials"] == 4
    assert rec["stage3"]["attempts"] >= 20
    assert {a: rec["stage3"]["test"][a]["trials"] for a in ("grasp", "squash", "bend")} == {"grasp": 2, "squash": 2, "bend": 2}
    for name in ("agent.npz", "grasp.npz", "causative.npz"):
        assert (tmp_path / name).stat().st_size > 0
    assert_clean_error(nc("demo", "--out", tmp_path / "bad", "--trials", "0"), 2, "trials")


def test_probe_command_writes_the_recording_and_figures(tmp_path):
    agent = make_touch_agent(0, backend="rate")
    train_touch(agent, touch_events=30, seed=0)
    from neurocausal.agentfile import save_agent

    path = save_agent(agent, tmp_path / "a.npz")
    out = subprocess.run([sys.executable, "-m", "neurocausal", "probe", str(path), "--out", str(tmp_path / "p"),
                          "--codegen", "numpy", "--x", "0.38", "--y", "0.05"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "spikes" in out.stdout
    for name in ("probe.npz", "raster.png", "rates.png", "f2f4_snapshot.png", "wiring.png"):
        assert (tmp_path / "p" / name).stat().st_size > 0
    bad = subprocess.run([sys.executable, "-m", "neurocausal", "probe", str(path), "--x", "0.9", "--y", "0.0",
                          "--out", str(tmp_path / "q")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "placements" in bad.stderr


@pytest.fixture(scope="module")
def causative_file(grasp_file):
    out = grasp_file.with_name("causative.npz")
    res = nc("train", "--stage", "causative", "--from", grasp_file, "--attempts", "30", "--out", out)
    assert res.returncode == 0, res.stderr
    assert "causative:" in res.stdout and "in 30 attempts" in res.stdout and "restricted" in res.stdout
    return out


def test_train_and_evaluate_causative(causative_file, agent_file, tmp_path):
    meta, _ = read_agent_file(causative_file)
    assert meta["kind"] == "causative_learner" and meta["stages"] == ["touch", "grasp", "causative"]
    js = tmp_path / "squash.json"
    out = nc("evaluate", causative_file, "--task", "squash", "--trials", "2", "--region", "restricted", "--json", js)
    assert out.returncode == 0, out.stderr
    rec = json.loads(js.read_text())
    assert rec["task"] == "squash" and rec["trials"] == 2 and len(rec["per_placement"]) == 2
    assert rec["success_rate"] == sum(p["success"] for p in rec["per_placement"]) / 2
    assert all(p["object"] == "squashable" and {"plan", "chosen_ok", "outcome"} <= set(p) for p in rec["per_placement"])
    assert nc("evaluate", causative_file, "--task", "bend", "--trials", "1").returncode == 0
    f = tmp_path / "p.json"
    f.write_text(json.dumps([{"object": "tube", "x": 0.35, "y": 0.1}]))
    assert_clean_error(nc("evaluate", causative_file, "--task", "bend", "--placements", f), 2, "lever")
    assert_clean_error(nc("evaluate", agent_file, "--task", "squash"), 2, "not a stage-3")
    assert_clean_error(nc("train", "--stage", "causative", "--from", agent_file, "--out", tmp_path / "c.npz"),
                       2, "stage-1 agent")
    assert_clean_error(nc("train", "--stage", "causative", "--out", tmp_path / "c.npz"), 2, "--from")
    assert_clean_error(nc("train", "--stage", "touch", "--touch-events", "3", "--region", "full",
                          "--out", tmp_path / "c.npz"), 2, "--region")
