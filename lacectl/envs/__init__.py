"""Gymnasium environments; importing this registers `lacectl/Shoe-v0` (extra `lacectl[gym]`)."""
from lacectl.envs.shoe import ENV_ID, ShoeEnv

__all__ = ["ENV_ID", "ShoeEnv"]
