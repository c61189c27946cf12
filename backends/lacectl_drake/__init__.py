"""Drake backend for lacectl: `lacectl.make_system("drake", scene)` (extra `lacectl[drake]`)."""
from .system import DrakeShoeSystem

__all__ = ["DrakeShoeSystem"]
