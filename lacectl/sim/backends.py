"""Registry of physics backends, found through the `lacectl.backends` entry-point group.

The core never imports a physics engine: a backend package declares
`[project.entry-points."lacectl.backends"] name = "package.module:Class"`.
"""
from __future__ import annotations

from importlib.metadata import entry_points

from lacectl.errors import BackendMismatchError, UnknownBackendError
from lacectl.sim.scene import SceneConfig, validate

GROUP = "lacectl.backends"


DEFAULT_BACKEND = "pybullet"   # where nothing given or recorded names one


def agreed_backend(given: str | None = None, **recorded) -> str:
    """The backend to run on: `given`, else the one the data record (recorded={what: backend or ''}),
    else DEFAULT_BACKEND. Data recorded on another backend than the one asked for is an error."""
    named = {what: b for what, b in recorded.items() if b}
    choice = given or next(iter(named.values()), None) or DEFAULT_BACKEND
    wrong = {what: b for what, b in named.items() if b != choice}
    if wrong:
        what, b = next(iter(wrong.items()))
        source = f"backend {given!r}" if given else f"the {next(iter(named))}'s backend {choice!r}"
        raise BackendMismatchError(f"the {what} was recorded on backend {b!r}, but {source} was asked for; "
                                   f"run it on {b!r} or rebuild it for {choice!r}")
    return choice


def available_backends() -> dict:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def backend_entry(name: str):
    """The installed backend `name`'s entry point, or an UnknownBackendError naming the installed ones."""
    found = available_backends()
    if name not in found:
        raise UnknownBackendError(f"unknown backend {name!r}; installed backends: {sorted(found) or 'none'}")
    return found[name]


def make_system(name: str = DEFAULT_BACKEND, scene: SceneConfig | None = None):
    """Build the shoe scene `scene` (default: SceneConfig()) on backend `name`."""
    entry = backend_entry(name)
    if scene is None:
        scene = SceneConfig()
    elif not isinstance(scene, SceneConfig):
        raise TypeError(f"scene = {scene!r}: expected a SceneConfig")
    validate(scene)        # again: fields may have been set since it was made
    return entry.load()(scene)
