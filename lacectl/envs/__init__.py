"""Gymnasium environments; importing this registers `lacectl/Shoe-v0` (extra `lacectl[gym]`).

`AgentPolicy` (lacectl.envs.agent) runs a trained agent through `evaluate()` like any other policy."""
from lacectl.envs.agent import AgentPolicy
from lacectl.envs.shoe import ACTION_MODES, ENV_ID, RESIDUAL_RANGE, ShoeEnv

__all__ = ["ACTION_MODES", "AgentPolicy", "ENV_ID", "RESIDUAL_RANGE", "ShoeEnv"]
