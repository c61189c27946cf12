"""Registry of physics backends, found through the `lacectl.backends` entry-point group.

The core never imports a physics engine: a backend package declares
`[project.entry-points."lacectl.backends"] name = "package.module:Class"`.
"""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, entry_points, version

from packaging.requirements import Requirement

from lacectl.errors import BackendMismatchError, MissingExtraError, UnknownBackendError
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


def _missing(requirement: str, extras: set) -> bool:
    """Whether `requirement` (a Requires-Dist line) is needed by one of `extras` and not installed."""
    req = Requirement(requirement)
    if req.marker is None or not any(req.marker.evaluate({"extra": e}) for e in extras):
        return False
    try:
        version(req.name)
    except PackageNotFoundError:
        return True
    return False


def missing_extras(ep) -> list[str]:
    """The extras a backend's entry point declares (`name = "module:Class [extra]"`) whose packages are not
    installed: found from the package metadata alone, without importing the engine."""
    extras = set(ep.extras)
    if not extras or ep.dist is None:
        return []
    return sorted(e for e in extras if any(_missing(r, {e}) for r in ep.dist.requires or []))


def registered_backends() -> dict:
    """Every backend an installed package registers, importable or not."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def available_backends() -> dict:
    """The backends that can be built here: registered, with the packages of their extras installed."""
    return {name: ep for name, ep in registered_backends().items() if not missing_extras(ep)}


def install_hint(ep) -> str:
    """The pip command that installs what backend `ep` lacks."""
    return f"pip install '{ep.dist.name}[{','.join(missing_extras(ep))}]'"


def backends_line() -> str:
    """'a, b; not installed: c (pip install ...)': the installed backends, then the others, for help and errors."""
    found, other = available_backends(), registered_backends()
    lacking = [f"{n} ({install_hint(ep)})" for n, ep in sorted(other.items()) if n not in found]
    return f"{', '.join(sorted(found)) or 'none'}" + (f"; not installed: {', '.join(lacking)}" if lacking else "")


def backend_entry(name: str):
    """The installed backend `name`'s entry point; a MissingExtraError saying what to install for one registered
    without its engine, an UnknownBackendError naming the installed ones for any other name."""
    registered = registered_backends()
    if name in registered and missing_extras(registered[name]):
        raise MissingExtraError(f"backend {name!r} is not installed: {install_hint(registered[name])}")
    if name not in registered:
        raise UnknownBackendError(f"unknown backend {name!r}; installed backends: {backends_line()}")
    return registered[name]


def make_system(name: str = DEFAULT_BACKEND, scene: SceneConfig | None = None):
    """Build the shoe scene `scene` (default: SceneConfig()) on backend `name`."""
    entry = backend_entry(name)
    if scene is None:
        scene = SceneConfig()
    elif not isinstance(scene, SceneConfig):
        raise TypeError(f"scene = {scene!r}: expected a SceneConfig")
    validate(scene)        # again: fields may have been set since it was made
    return entry.load()(scene)


def registered_with_robot(kind: str) -> list[str]:
    """The installed backends whose engine can carry the grippers as `kind` (scene.robot.kind), for an error
    message: each is imported to ask it."""
    found = []
    for name, ep in sorted(available_backends().items()):
        try:
            if kind in getattr(ep.load(), "robots", ("floating",)):
                found.append(name)
        except ImportError:
            continue
    return found
