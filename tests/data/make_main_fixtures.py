"""Write the small agent files of tests/data with the code of the checkout this runs in
(they were made with main at 5524958, before each class declared its state: run with
that checkout's interpreter, e.g. ``/work/base/.venv/bin/python tests/data/make_main_fixtures.py OUTDIR``).

Untrained-ish agents keep the files small: the maps are mostly zeros and compress well."""
import pathlib
import sys

from neurocausal.agentfile import save_agent
from neurocausal.causative import CausativeLearner
from neurocausal.grasp import GraspLearner, GraspParams
from neurocausal.training import OBJECT_KINDS, make_touch_agent, touch_world, train_causative_stage, train_grasp, train_touch

out = pathlib.Path(sys.argv[1])
world = touch_world()
agent = make_touch_agent(7, "rate", "numpy", joint_limits=world.geometry.limits)
train_touch(agent, touch_events=1, world=world)
save_agent(agent, out / "main_touch.npz")
learner = GraspLearner(agent, GraspParams(removal_distance=0.06))
train_grasp(learner, attempts=3, world=world)
save_agent(learner, out / "main_grasp.npz")
cl = CausativeLearner(learner, OBJECT_KINDS)
train_causative_stage(cl, attempts=3)
save_agent(cl, out / "main_causative.npz")
