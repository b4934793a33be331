"""An optional Gymnasium environment on the arm world (thesis §3.2, §4.2-4.3, §5.1).

`ReachEnv` wraps one `World`: an action is a *goal motor state* (thesis §3.2.3: the brain
sets a goal, the spinal PID drives the joints toward it while the goal may change), the
observation is proprioception plus the attended object's retinal centroid (§4.2.2), and the
reward is the world's graded outcome (§4.1.2, §4.3.4) or one causative event on the target
(§5.1.2). Events on other objects earn nothing: the reward comes only from the object the
agent attends to and acts on (the attention gate of §5.1.2).

Needs ``gymnasium`` (``pip install neurocausal[gym]``); `neurocausal.worlds` itself does not
import this module. Importing it registers ``"neurocausal/Reach-v0"``; without an import,
``gymnasium.make("neurocausal.worlds.gym:neurocausal/Reach-v0")`` does both (Gymnasium 1.x
has no plugin entry points: the module prefix is its way to name an unloaded module).

    >>> import gymnasium
    >>> from neurocausal.worlds.gym import ReachEnv
    >>> env = ReachEnv(objects=("tube",), task="touch")
    >>> obs, info = env.reset(seed=0)
"""
from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from neurocausal.errors import ParameterError, check_int

from .scene import Outcome, World, WorldConfig

TASKS = ("outcome", "touch", "grasp", "squash", "bend")
OBS_FIELDS = ("q1", "q2", "dq1", "dq2", "touch", "fingers_closed", "retina_x", "retina_y", "visible")
_MAX_DQ = 50.0  # rad/s, the observation's velocity bound (clipped)


class ReachEnv(gymnasium.Env):
    """Reach, grasp and causative actions on one attended object, as a Gymnasium Env.

    Parameters
    ----------
    objects : sequence of str
        Object kinds in the scene (see `World`).
    target : str, optional
        The attended object's name; default the first object. ``reset(options={"target":
        name})`` changes it for one episode.
    task : str
        ``"outcome"`` (default): the graded reward of thesis §4.1.2 on the target, touch
        0.25 < unstable grasp 0.5 < stable grasp 1.0, paid as increments so that an
        episode's return is its outcome's reward; when the fingers hold the target the
        scripted lift test of §4.3.4 runs inside that step and ends the episode.
        ``"touch"``, ``"grasp"``, ``"squash"``, ``"bend"``: reward 1 and termination at the
        first such event on the target (§5.1.2).
    control_steps : int
        `World.step` calls (each ``config.control_dt`` s) per action: the goal is held that
        long. Default 5 (0.1 s).
    max_steps : int
        Actions per episode before truncation (the step budget). Default 40 (4 s).
    region : str
        Where sampled placements fall: ``"full"`` or ``"restricted"`` (§5.1.6).
    config : WorldConfig, optional
    render_mode : None or ``"rgb_array"``
        ``render()`` then returns an (H, W, 3) uint8 frame drawn by `render.draw_frame`.

    Notes
    -----
    Action: ``Box(2,)`` float32, the (shoulder, elbow) goal in rad within the joint limits.
    Observation: ``Box(9,)`` float32, fields `OBS_FIELDS`: joint angles (rad), joint
    velocities (rad/s, clipped to +-50), touch score in [0, 1] (§4.2.3), fingers closed
    (0/1), the target's retinal centroid in [-1, 1]^2 (§4.2.2; 0 when out of view) and
    whether it is in view (0/1).
    Randomness (the placements) comes only from ``self.np_random``, which the world shares.
    ``info``: ``target``, ``placements``, ``outcome`` (name), ``hand_distance`` (m, §4.2.4),
    ``events`` (new events on any object: (time, object, kind, part, value)) and
    ``is_success``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, objects=("tube",), target: str | None = None, task: str = "outcome",
                 control_steps: int = 5, max_steps: int = 40, region: str = "full",
                 config: WorldConfig | None = None, render_mode: str | None = None):
        if task not in TASKS:
            raise ParameterError("ReachEnv.task", task, f"one of {TASKS}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError("ReachEnv.render_mode", render_mode, f"None or one of {self.metadata['render_modes']}")
        if region not in ("full", "restricted"):
            raise ParameterError("ReachEnv.region", region, "'full' or 'restricted'")
        self.control_steps = check_int("ReachEnv.control_steps", control_steps, 1, 10000)
        self.max_steps = check_int("ReachEnv.max_steps", max_steps, 1, 10 ** 7)
        self.world = World(config, objects=objects)
        if not self.world.names:
            raise ParameterError("ReachEnv.objects", objects, "at least one object kind")
        if target is not None:
            self.world._check_name(target)
        self.default_target = target if target is not None else self.world.names[0]
        self.target = self.default_target
        self.task, self.region, self.render_mode = task, region, render_mode
        self.metadata = dict(self.metadata, render_fps=1.0 / (self.world.config.control_dt * self.control_steps))
        lim = self.world.geometry.limits  # (2, 2): rows shoulder, elbow; columns low, high
        self.action_space = spaces.Box(low=lim[:, 0].astype(np.float32), high=lim[:, 1].astype(np.float32),
                                       dtype=np.float32)
        low = np.array([lim[0, 0], lim[1, 0], -_MAX_DQ, -_MAX_DQ, 0, 0, -1, -1, 0], dtype=np.float32)
        high = np.array([lim[0, 1], lim[1, 1], _MAX_DQ, _MAX_DQ, 1, 1, 1, 1, 1], dtype=np.float32)
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
        self._fig = None
        self._steps = 0
        self._n_events = 0
        self._level = Outcome.NONE
        self._placements = dict(self.world.placements)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: a rebuilt scene, placements drawn from ``self.np_random``.

        Parameters
        ----------
        seed : int, optional
            Reseeds ``self.np_random``.
        options : dict, optional
            ``"target"``: the attended object this episode; ``"placements"``, ``"region"``,
            ``"q0"``: as in `World.reset`.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        target = options.pop("target", self.default_target)
        self.world._check_name(target)
        self.target = target
        options.setdefault("region", self.region)
        self.world.np_random = self.np_random  # one stream of randomness: the env's
        _, winfo = self.world.reset(seed=None, options=options)
        self._steps, self._n_events = 0, 0
        self._level = Outcome.NONE
        self._placements = winfo["placements"]
        return self._observation(), self._make_info([], False)

    def step(self, action):
        """Hold the goal motor state ``action`` for ``control_steps`` world steps.

        Returns (obs, reward, terminated, truncated, info). The goal is clipped to the joint
        limits (as `World.set_goal` does).
        """
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ParameterError("ReachEnv.action", action, "a (shoulder, elbow) goal of shape (2,)")
        w = self.world
        w.set_goal(a)
        success = False
        for _ in range(self.control_steps):
            w.step()
            success = self._success()
            if success:
                break
        lifted = False
        if self.task == "outcome" and w.grasped_object() == self.target:
            w.lift_test()  # §4.3.4: the scripted lift decides unstable vs stable
            lifted = True
        reward, success = self._reward(success)
        self._steps += 1
        terminated = bool(success or lifted)
        truncated = bool(not terminated and self._steps >= self.max_steps)
        new = w.events[self._n_events:]
        self._n_events = len(w.events)
        return self._observation(), reward, terminated, truncated, self._make_info(new, success)

    def render(self):
        """The scene now as an (H, W, 3) uint8 RGB array (``render_mode="rgb_array"``),
        drawn on a matplotlib Agg canvas by `render.draw_frame`; None without a mode."""
        if self.render_mode is None:
            return None
        from .render import draw_frame

        if self._fig is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._fig = Figure(figsize=(4, 4.2), dpi=60)
            FigureCanvasAgg(self._fig)
            self._ax = self._fig.add_subplot()
        draw_frame(self._ax, self.world.snapshot(), title=f"{self.task} {self.target}")
        self._fig.canvas.draw()
        return np.asarray(self._fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self):
        self._fig = None

    # ------------------------------------------------------------------ internals
    def _success(self) -> bool:
        if self.task == "outcome":
            return False
        kind = self.task
        # A hit with an arm link (touch part "arm") is not the hand's touch.
        return any(e.kind == kind and e.object == self.target and e.part != "arm"
                   for e in self.world.events[self._n_events:])

    def _reward(self, event_success: bool):
        if self.task != "outcome":
            return (1.0 if event_success else 0.0), event_success
        level = self.world.outcome(self.target)
        reward = level.reward - self._level.reward
        self._level = level
        return float(reward), level == Outcome.STABLE_GRASP

    def _observation(self) -> np.ndarray:
        w = self.world
        q, dq = w.joint_angles(), w.joint_velocities()
        c = w.percept(self.target).centroid
        visible = bool(np.all(np.isfinite(c)))
        u, v = (float(c[0]), float(c[1])) if visible else (0.0, 0.0)
        obs = np.array([q[0], q[1], dq[0], dq[1], w.touch_score(self.target), float(w.fingers_closed),
                        u, v, float(visible)], dtype=np.float32)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def _make_info(self, new_events, success: bool) -> dict:
        w = self.world
        return {"target": self.target, "placements": dict(self._placements), "outcome": w.outcome(self.target).name,
                "hand_distance": w.hand_distance(self.target),
                "events": [(e.time, e.object, e.kind, e.part, e.value) for e in new_events],
                "is_success": bool(success)}


ENV_ID = "neurocausal/Reach-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="neurocausal.worlds.gym:ReachEnv")

__all__ = ["ENV_ID", "OBS_FIELDS", "ReachEnv", "TASKS"]
