"""lacectl: control research for robotic shoe tying."""
from .backends import available_backends, make_system
from .conditions import InitialCondition, load_condition_set, sample_conditions
from .primitives import Move, OpenLoopPolicy
from .scene import ConfigError, SceneConfig

__all__ = ["available_backends", "make_system", "InitialCondition", "load_condition_set",
           "sample_conditions", "Move", "OpenLoopPolicy", "ConfigError", "SceneConfig"]
__version__ = "0.1.0"
