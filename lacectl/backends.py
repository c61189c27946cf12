"""Registry of physics backends, found through the `lacectl.backends` entry-point group.

The core never imports a physics engine: a backend package declares
`[project.entry-points."lacectl.backends"] name = "package.module:Class"`.
"""
from __future__ import annotations

from importlib.metadata import entry_points

from .scene import SceneConfig, validate

GROUP = "lacectl.backends"


class UnknownBackendError(ValueError):
    pass


def available_backends() -> dict:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def make_system(name: str = "pybullet", scene: SceneConfig | None = None):
    """Build the shoe scene `scene` (default: SceneConfig()) on backend `name`."""
    found = available_backends()
    if name not in found:
        raise UnknownBackendError(f"unknown backend {name!r}; installed backends: {sorted(found) or 'none'}")
    if scene is None:
        scene = SceneConfig()
    elif not isinstance(scene, SceneConfig):
        raise TypeError(f"scene = {scene!r}: expected a SceneConfig")
    validate(scene)        # again: fields may have been set since it was made
    return found[name].load()(scene)
