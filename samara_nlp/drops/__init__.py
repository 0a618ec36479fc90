"""Drop records of falling seeds, [samara-dyn]: tracking two orthographic
views, trajectory analysis (kinematics, thrust, rates), statistics across
drops, and synthetic drops for closed-loop tests."""
from .io import DropDataError, FrameSource, Trajectory, read_trajectory
from .kinematics import Kinematics, analyse

__all__ = ["DropDataError", "FrameSource", "Trajectory", "read_trajectory", "Kinematics", "analyse"]
