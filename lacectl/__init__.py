"""lacectl: control research for robotic shoe tying."""
from lacectl.sim.backends import available_backends, make_system
from lacectl.sim.inputs import InitialCondition
from lacectl.task.conditions import load_condition_set, sample_conditions
from lacectl.controllers.demonstration import Demonstration
from lacectl.controllers.mpc import AISMPC
from lacectl.controllers.policies import ClosedLoopPolicy, OpenLoopPolicy
from lacectl.sim.inputs import Move
from lacectl.run.rollout import rollout, run_demonstration
from lacectl.run.trajectory import Trajectory
from lacectl.task.conditions import write_condition_set
from lacectl.task.task import Task
from lacectl.errors import ConfigError, LacectlError, MoveError, PolicyError, UnknownBackendError
from lacectl.sim.scene import SceneConfig

__all__ = ["AISMPC", "available_backends", "make_system", "InitialCondition", "load_condition_set",
           "sample_conditions", "Demonstration", "Move", "OpenLoopPolicy", "ClosedLoopPolicy", "Trajectory", "rollout",
           "run_demonstration", "SceneConfig", "Task", "write_condition_set", "LacectlError", "ConfigError",
           "MoveError", "PolicyError", "UnknownBackendError"]
__version__ = "0.1.0"
