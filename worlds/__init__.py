"""The physical world (thesis §3.2, §4.2, §5.1.5): a pymunk arm, hand and objects. Knows no brains."""
from .camera import Camera, CameraConfig, VisualPercept
from .kinematics import ArmGeometry, forward, inverse, inverse_any
from .arm import ArmConfig, HandConfig
from .objects import KINDS, Lever, LeverConfig, Squashable, SquashableConfig, Tube, TubeConfig
from .scene import ARM_PART, EVENT_KINDS, HAND_PARTS, REGIONS, Event, Outcome, World, WorldConfig, WorkspaceConfig

__all__ = [
    "ARM_PART", "ArmConfig", "ArmGeometry", "Camera", "CameraConfig", "EVENT_KINDS", "Event", "HAND_PARTS", "HandConfig", "KINDS",
    "Lever", "LeverConfig", "Outcome", "REGIONS", "Squashable", "SquashableConfig", "Tube", "TubeConfig",
    "VisualPercept", "World", "WorldConfig", "WorkspaceConfig", "forward", "inverse", "inverse_any",
]
