"""Success checks: stage 1 (both laces lifted) geometrically, the first throw topologically.

Stage 1 (thesis Fig. 4-4): each lace is held up by its own gripper, i.e. the
lace touches that gripper and the lace keypoint nearest the gripper is above
the shoe top. Stage 2, the first throw (the half knot of thesis Fig. 2-1),
judged independently of any viewing direction (docs/knots.md): the two laces,
each from the shoe to its tip, wind round each other by a Gauss linking
integral |Lk| >= FIRST_THROW_LINK (calibrated on hand-built curves: hanging
apart ~0, crossed once 0.42-0.51, wrapped once 0.86-0.98, twice 1.76-1.94), and
they cross within FIRST_THROW_REACH of the shoe top; the stage is judged after
the grippers have held still for STAGES[2].settle seconds (lacectl.task.task).

Stage 3, the bow's loops (issue 27): each lace leaves the knot core (the ball of BOW_CORE_RADIUS round where
the laces cross) and comes back into it in a loop at least LOOP_LINKS of its links long, and its own gripper
pinches that loop (lacectl.task.grasp: held between the fingers, not hooked).

Stage 4, the second throw (issue 27): the loops crossed and pulled through each other, still held; cutting both
loops at their tips (keeping the piece on the shoe) leaves a square knot (lacectl.task.knots.unslip). Stage 5,
the bow: both grippers have let go, the laces have settled for STAGES[5].settle seconds, and check_bow passes (the
whole lace the unknot, a loop of LOOP_LINKS links out of the core each side, tails, and a square knot once the
loops are cut). Both read knots with the radial closure (docs/knots.md); no demonstration reaches them yet.

The old check (laces_wrap, tie_success: net signed crossings of at least one
full twist in one of three axis projections) is kept as a diagnostic only: it
sees a wrap from a lucky side, not a knot.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lacectl.sim.lace_geometry import N_KEYPOINTS
from lacectl.sim.inputs import ARMS
from lacectl.task.grasp import holds
from lacectl.task.knots import (FIRST_THROW_LINK, check_bow, check_first_throw, find_loops, knot_invariants,
                                lace_halves, unslip)

MID = N_KEYPOINTS // 2  # keypoint 27 is the middle of the connector
FIRST_THROW_REACH = 0.15  # m from the shoe top's centre: a throw tight against the shoe, not a wrap in the air
SOUND_FORCE = 100.0       # N: a run that presses a lace harder with a gripper is not physically sound (issue 26)
SOUND_EXCESS = 0.05       # rad: nor one with a lace joint further past its limit
BOW_CORE_RADIUS = 0.08    # m round the laces' crossing: the knot core the bow's loops leave and come back to
LOOP_LINKS = 4            # a loop is at least this many (median) links long out of the core


def stage1_success(obs, gripper_lace_contacts: np.ndarray, shoe_top: float) -> tuple[bool, str]:
    """Both laces lifted, each by its own gripper. Returns (success, why not)."""
    halves = lace_halves(obs.keypoints, MID)
    for arm, (name, curve) in enumerate(zip(("left", "right"), halves)):
        if not gripper_lace_contacts[arm, arm]:
            return False, f"{name} gripper does not touch the {name} lace"
        d = np.linalg.norm(curve - obs.gripper_positions[arm], axis=1)
        z = curve[int(np.argmin(d)), 2]
        if z <= shoe_top:
            return False, f"{name} lace near its gripper is at z = {z:.3f}, below the shoe top {shoe_top:.3f}"
    return True, ""


@dataclass(frozen=True)
class Crossing:
    """Where segment i of curve a crosses segment j of curve b in the projection."""
    i: int
    j: int
    a_over: bool
    sign: int     # +1 right-handed, -1 left-handed


def _projection_basis(view: np.ndarray):
    v = np.asarray(view, dtype=float)
    v = v / np.linalg.norm(v)
    helper = np.array([1.0, 0, 0]) if abs(v[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(v, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(v, e1), v


def crossings(a: np.ndarray, b: np.ndarray, view=(0.0, 0.0, 1.0)) -> list[Crossing]:
    """Crossings of polyline a with polyline b seen along `view` (towards the viewer)."""
    e1, e2, v = _projection_basis(view)
    A2, B2 = np.c_[a @ e1, a @ e2], np.c_[b @ e1, b @ e2]
    out = []
    for i in range(len(a) - 1):
        p, r = A2[i], A2[i + 1] - A2[i]
        for j in range(len(b) - 1):
            q, s = B2[j], B2[j + 1] - B2[j]
            den = r[0] * s[1] - r[1] * s[0]
            if abs(den) < 1e-12:
                continue
            qp = q - p
            t = (qp[0] * s[1] - qp[1] * s[0]) / den
            u = (qp[0] * r[1] - qp[1] * r[0]) / den
            if 0 <= t < 1 and 0 <= u < 1:
                ha = (a[i] + t * (a[i + 1] - a[i])) @ v
                hb = (b[j] + u * (b[j + 1] - b[j])) @ v
                over, under = ((a[i + 1] - a[i], b[j + 1] - b[j]) if ha > hb
                               else (b[j + 1] - b[j], a[i + 1] - a[i]))
                sign = int(np.sign(np.dot(np.cross(over, under), v)))
                out.append(Crossing(i, j, bool(ha > hb), sign))
    return out


def gauss_word(a: np.ndarray, b: np.ndarray, view=(0.0, 0.0, 1.0)) -> str:
    """The crossings of lace a with lace b as a Gauss word, a string: along a in order, O/U (a over or under),
    crossing number, sign. (task.knots.gauss_code is a GaussCode of one closed curve.)"""
    cs = sorted(crossings(a, b, view), key=lambda c: c.i)
    return " ".join(f"{'O' if c.a_over else 'U'}{k + 1}{'+' if c.sign > 0 else '-'}"
                    for k, c in enumerate(cs))


def laces_wrap(a: np.ndarray, b: np.ndarray, view=(0.0, 0.0, 1.0)) -> bool:
    """True if the two laces twist around each other at least once (|sum of signs| >= 2)."""
    return abs(sum(c.sign for c in crossings(a, b, view))) >= 2


def tie_success(obs, views=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0))) -> bool:
    """The full tie: the laces wrap each other seen along some axis. Lace a runs tip to shoe here, so the
    shoe point both halves share ends a's last segment, which `crossings` leaves out (not a crossing)."""
    a, b = lace_halves(obs.keypoints, MID)
    return any(laces_wrap(a[::-1], b, v) for v in views)


def laces_lifted(system, obs) -> tuple[bool, str]:
    """Stage 1's check on a system: both laces lifted, each by its own gripper."""
    shoe = system.scene.shoe
    return stage1_success(obs, system.gripper_lace_contacts(), shoe.center[2] + shoe.radius)


def shoe_top(scene) -> np.ndarray:
    """The centre of the shoe's top: where a throw should sit."""
    c = scene.shoe.center
    return np.array([c[0], c[1], c[2] + scene.shoe.radius])


def first_throw(system, obs) -> tuple[bool, str]:
    """Stage 2's check: the laces' first throw, tight against the shoe (module docstring)."""
    r = check_first_throw(obs.keypoints, shoe_top(system.scene), FIRST_THROW_REACH, shoe_index=MID)
    if abs(r.linking) < FIRST_THROW_LINK:
        return False, (f"no first throw: the laces wind round each other by |Lk| = {abs(r.linking):.3f}, "
                       f"a throw needs {FIRST_THROW_LINK}")
    if not r.ok:
        return False, (f"the throw is not at the shoe: the laces cross {r.distance:.2f} m from its top "
                       f"(at most {FIRST_THROW_REACH})")
    return True, ""


def _distance_to_polyline(points: np.ndarray, p: np.ndarray) -> float:
    a, b = points[:-1], points[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


def _knot_loops(system, obs):
    """Where the laces cross near the shoe top (the knot core's centre, None where they never come close), each
    side's loops out of the core of at least LOOP_LINKS links (farthest tip first), and that length (m)."""
    r = check_first_throw(obs.keypoints, shoe_top(system.scene), FIRST_THROW_REACH, shoe_index=MID)
    shortest = LOOP_LINKS * float(np.median(system.scene.lace.link_lengths))
    if r.crossing_point is None:
        return None, ([], []), shortest
    loops = find_loops(obs.keypoints, r.crossing_point, BOW_CORE_RADIUS, shoe_index=MID)[:2]
    return r.crossing_point, loops, shortest


def _no_loop(name, found, shortest) -> str:
    return (f"no {name} loop of {shortest:.2f} m out of the knot core ({len(found)} shorter: "
            f"{', '.join(f'{lp.length:.2f} m' for lp in found) or 'none'})")


def loops_formed(system, obs) -> tuple[bool, str]:
    """Stage 3's check: a loop of each lace out of the knot core, pinched by that lace's gripper (module
    docstring)."""
    core, loops, shortest = _knot_loops(system, obs)
    if core is None:
        return False, "no knot core: the laces never come close to each other"
    held = holds(system)
    for k, (name, found) in enumerate(zip(ARMS, loops)):
        long = [lp for lp in found if lp.length >= shortest]
        if not long:
            return False, _no_loop(name, found, shortest)
        pinched = [obs.gripper_positions[k] + obs.gripper_rotations[k] @ np.array([h.x, h.y, 0.0])
                   for h in held[k] if h.lace == name]
        near = system.scene.lace.radius + 0.02
        if not any(_distance_to_polyline(obs.keypoints[lp.start - 1:lp.end + 2], p) < near
                   for lp in long for p in pinched):
            where = "it pinches the lace elsewhere" if pinched else "it pinches nothing"
            return False, f"the {name} gripper does not pinch the {name} loop ({where})"
    return True, ""


def second_throw(system, obs) -> tuple[bool, str]:
    """Stage 4's check: cutting each side's farthest loop at its tip leaves a square knot (module docstring)."""
    core, loops, shortest = _knot_loops(system, obs)
    if core is None:
        return False, "no knot core: the laces never come close to each other"
    long = [[lp for lp in found if lp.length >= shortest] for found in loops]
    for name, found, kept in zip(ARMS, loops, long):
        if not kept:
            return False, _no_loop(name, found, shortest)
    knot = unslip(obs.keypoints, [long[0][0], long[1][0]], MID)
    if knot.name == "square":
        return True, ""
    return False, (f"no second throw: cutting both loops at their tips leaves det {knot.determinant}, v2 {knot.v2}, "
                   f"v3 {knot.v3} ({knot.name}), where a second throw leaves a square knot")


def bow_tied(system, obs) -> tuple[bool, str]:
    """Stage 5's check: the grippers hold no lace, and check_bow passes round the knot core (module docstring)."""
    held = [name for name, h in zip(ARMS, holds(system)) if h]
    if held:
        return False, f"the {' and '.join(held)} gripper still pinches a lace: a bow is judged once both let go"
    core, _, shortest = _knot_loops(system, obs)
    if core is None:
        return False, "no knot core: the laces never come close to each other"
    r = check_bow(obs.keypoints, core, BOW_CORE_RADIUS, shoe_index=MID, min_loop_length=shortest)
    return (True, "") if r else (False, f"no bow: {r.reason}")


def tie_numbers(system, obs) -> dict:
    """What the tie checks measure, for reports and pictures: the laces' linking integral, how far from the
    shoe top they cross, the whole lace's knot invariants, and the old axis-projection wrap (a diagnostic)."""
    r = check_first_throw(obs.keypoints, shoe_top(system.scene), FIRST_THROW_REACH, shoe_index=MID)
    inv = knot_invariants(obs.keypoints)
    return {"linking": float(r.linking), "crossing_from_shoe_top_m": float(r.distance),
            "whole_lace": inv.name, "determinant": inv.determinant, "v2": inv.v2, "v3": inv.v3,
            "axis_wrap": bool(tie_success(obs))}
