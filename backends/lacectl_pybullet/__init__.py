"""PyBullet backend for lacectl: `lacectl.make_system("pybullet", scene)`."""
from .system import PyBulletShoeSystem

__all__ = ["PyBulletShoeSystem"]
