"""Robot descriptions and loaders: example-robot-data arms by name, arms shipped
here (``iiwa14``), and a user's URDF with an optional SRDF."""

from .loader import RobotLoadError, known_robots, load_robot
from .robot import Robot, RobotSpec

__all__ = ["Robot", "RobotLoadError", "RobotSpec", "known_robots", "load_robot"]
