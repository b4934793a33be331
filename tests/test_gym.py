"""The optional Gymnasium environment (CONVENTIONS 6, 12): env checker, seeding, rendering."""
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.worlds import inverse  # noqa: E402
from neurocausal.worlds.gym import ENV_ID, OBS_FIELDS, ReachEnv  # noqa: E402


@pytest.mark.parametrize("kwargs", [dict(objects=("tube", "lever")),
                                    dict(objects=("squashable",), task="squash", region="restricted")])
def test_env_checker_passes(kwargs):
    # Through gymnasium.make, so the checker also tries the render modes from the spec.
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Advice, not a failure: the action is a goal motor state in rad (thesis §3.2.3),
        # deliberately not rescaled to [-1, 1].
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(env.unwrapped)
    assert env.observation_space.shape == (len(OBS_FIELDS),)


def _rollout(seed, n=25, **kwargs):
    env = ReachEnv(**kwargs)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [np.concatenate([obs, [0, 0, 0]])]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(np.concatenate([obs, [r, term, trunc]]))
        if term or trunc:
            obs, info = env.reset()
            out.append(np.concatenate([obs, [0, 0, 0]]))
    return np.array(out), info["placements"]


def test_seeding_gives_identical_rollouts():
    # Exact (==): placements come from env.np_random only, the physics is deterministic.
    kw = dict(objects=("tube", "squashable", "lever"), max_steps=10)
    a, pa = _rollout(5, **kw)
    b, pb = _rollout(5, **kw)
    c, pc = _rollout(6, **kw)
    assert np.array_equal(a, b) and pa == pb
    assert pa != pc


def test_rgb_frame():
    env = ReachEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.shape[:2] == (252, 240)  # 4 x 4.2 in at 60 dpi
    assert frame.min() < 100 < 200 < frame.max()  # a drawing, not a blank canvas
    assert ReachEnv().render() is None  # no render mode: nothing drawn
    env.close()


def test_graded_reward_is_the_outcome_and_a_stable_grasp_ends_it():
    # The scripted grasp of plans.grasp as goal motor states: in front of the tube, then
    # just beyond its surface (the reflex closes the fingers); the env then runs the lift
    # test. The return is the stable grasp's reward, 1.0, paid in increments: 0.25 at
    # the touch, the rest when the grasp and the lift follow.
    env = ReachEnv(objects=("tube",), max_steps=60)
    obs, info = env.reset(seed=1)
    centre = np.asarray(info["placements"]["tube"])
    c = env.world.config
    ext = c.hand.palm_radius + c.tube.radius
    rewards, term = [], False
    for i in range(60):
        q = inverse(centre, "down", env.world.geometry, ext + 0.07 if i < 15 else ext - 0.01)
        obs, r, term, trunc, info = env.step(q.astype(np.float32))
        rewards.append(r)
        if term or trunc:
            break
    assert term and info["is_success"] and info["outcome"] == "STABLE_GRASP"
    assert sum(rewards) == pytest.approx(1.0)
    paid = [r for r in rewards if r]
    assert paid[0] == 0.25 and all(r > 0 for r in paid)


def test_touch_task_terminates_with_reward_one():
    env = ReachEnv(objects=("tube",), task="touch")
    obs, info = env.reset(seed=2)
    centre = np.asarray(info["placements"]["tube"])
    ext = env.world.config.hand.palm_radius + env.world.config.tube.radius
    for i in range(40):
        q = inverse(centre, "down", env.world.geometry, ext + 0.07 if i < 15 else ext - 0.005)
        obs, r, term, trunc, info = env.step(q)
        if term or trunc:
            break
    assert term and r == 1.0 and info["is_success"]
    assert info["hand_distance"] == 0.0 and obs[OBS_FIELDS.index("touch")] > 0


def test_bad_arguments_and_importing_worlds_needs_no_gymnasium():
    with pytest.raises(ParameterError, match="ReachEnv.task"):
        ReachEnv(task="juggle")
    with pytest.raises(ParameterError, match="ReachEnv.render_mode"):
        ReachEnv(render_mode="human")
    with pytest.raises(ParameterError, match="object"):
        ReachEnv(objects=("tube",), target="lever")
    code = "import sys, neurocausal.worlds; assert 'gymnasium' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_env_id_works_from_a_fresh_interpreter():
    """``gymnasium.make`` with the module-prefixed id, no import of ours first (README)."""
    import subprocess
    import sys

    code = ("import gymnasium; env = gymnasium.make('neurocausal.worlds.gym:neurocausal/Reach-v0'); "
            "obs, info = env.reset(seed=0); print(obs.shape, env.action_space.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "(9,) (2,)" in out.stdout
