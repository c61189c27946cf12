"""lacectl: control research for robotic shoe tying."""
from .backends import available_backends, make_system
from .conditions import InitialCondition, load_condition_set, sample_conditions
from .demonstration import Demonstration
from .mpc import AISMPC
from .policies import ClosedLoopPolicy, OpenLoopPolicy, PolicyError
from .primitives import Move
from .rollout import Trajectory, rollout, run_demonstration
from .scene import ConfigError, SceneConfig

__all__ = ["AISMPC", "available_backends", "make_system", "InitialCondition", "load_condition_set",
           "sample_conditions", "Demonstration", "Move", "OpenLoopPolicy", "ClosedLoopPolicy", "PolicyError", "Trajectory", "rollout",
           "run_demonstration", "ConfigError", "SceneConfig"]
__version__ = "0.1.0"
