"""MuJoCo backend for lacectl: `lacectl.make_system("mujoco", scene)` (extra `lacectl[mujoco]`)."""
from .system import MuJoCoShoeSystem

__all__ = ["MuJoCoShoeSystem"]
