"""The shoe scene in MuJoCo, built from the same SceneConfig as every backend.

Laces are chains of capsules, two hinges per link (x then y: no twist, no
stretch); MuJoCo's parent filter keeps adjacent links from colliding, every
other pair collides. Each lace's anchor link is a mocap body, so an initial
condition moves it without touching the model. Grippers are floating bodies on
three slides and three hinges; the thesis's spatial PID is MuJoCo's own PD
actuators on those joints (integrated implicitly, see docs/scene-model.md), its
small integral term and the setpoint generator run in Python every
`controller.update_period`, so the physics runs `nstep` steps at a time in C.

The model is compiled once; reset() (the control flow is ShoeSystem's) restores
it with mj_resetData, which is exact, and never rebuilds. Engine settings live in the scene's
`backend: {mujoco: {...}}`, read as MuJoCoSettings.
"""
from __future__ import annotations

import dataclasses
import inspect
import math
import os
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")   # offscreen rendering without a display

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from lacectl.errors import ConfigError  # noqa: E402
from lacectl.sim.scene import (MAX_GAIN, MAX_MASS, MAX_TIMESTEP, REACH, backend_settings, choice,  # noqa: E402
                               number, numbers)
from lacectl.sim.lace_geometry import angles_towards, hanging_angles  # noqa: E402
from lacectl.sim import palette  # noqa: E402
from lacectl.sim.system import DEFAULT_CAMERA, SIDES, ShoeSystem, SystemInfo  # noqa: E402
NAMES = ("left", "right")


@dataclass(frozen=True)
class MuJoCoSettings:
    """MuJoCo's engine settings, the scene's `backend: {mujoco: {...}}` (docs/scene-model.md); each one not given
    keeps its default here."""
    timestep: float | None = number(0.005, 0, MAX_TIMESTEP, lo_open=True,
                                    doc="s; None: the scene's sim.timestep (PyBullet's 1 ms)")
    integrator: str = choice("implicitfast", ("Euler", "RK4", "implicit", "implicitfast"))
    cone: str = choice("pyramidal", ("pyramidal", "elliptic"))
    impratio: float = number(1.0, 0, 1000.0, lo_open=True,
                             doc="friction-to-normal impedance ratio (elliptic cones): higher slips less")
    solver: str = choice("Newton", ("PGS", "CG", "Newton"))
    tolerance: float = number(1e-8, 0, 1.0, doc="the solver stops once its cost improves less (0: never early)")
    solref: tuple = numbers((0.02, 1.0), 2, 0, 10.0, lo_open=True,
                            doc="contact time constant [s], at least 2 x timestep, and damping ratio (MuJoCo's)")
    solimp: tuple = numbers((0.9, 0.95, 0.001), 3, 0, 1.0, doc="dmin, dmax, width [m]")
    margin: float = number(0.0, 0, REACH, doc="m")
    condim: int = choice(3, (1, 3, 4, 6), doc="contact dimensions: frictionless, sliding, + torsional, + rolling")
    armature: float = number(1e-4, 0, MAX_MASS, doc="kg m^2 on each lace hinge")
    finger_kp: float = number(4000.0, 0, MAX_GAIN, doc="N/m, the original's finger PD")
    finger_kd: float = number(5.0, 0, MAX_GAIN, doc="N s/m")


WARNINGS = {mujoco.mjtWarning.mjWARN_BADQACC: "bad acceleration (unstable)",
            mujoco.mjtWarning.mjWARN_BADQPOS: "bad position", mujoco.mjtWarning.mjWARN_BADQVEL: "bad velocity",
            mujoco.mjtWarning.mjWARN_CONTACTFULL: "contact buffer full",
            mujoco.mjtWarning.mjWARN_CNSTRFULL: "constraint buffer full"}


def engine_settings(scene) -> MuJoCoSettings:
    """The scene's MuJoCo settings (lacectl.sim.scene.backend_settings), the timestep resolved; a ConfigError for a
    contact time constant under two timesteps (where MuJoCo would quietly raise it to that)."""
    eng = backend_settings(scene, "mujoco", MuJoCoSettings)
    if eng.timestep is None:
        eng = dataclasses.replace(eng, timestep=scene.sim.timestep)
    if eng.solref[0] < 2 * eng.timestep:
        raise ConfigError(f"scene.backend.mujoco.solref = {list(eng.solref)!r}: the time constant must be "
                          f">= 2 x timestep = {2 * eng.timestep}")
    return eng


def _rpy_matrix(rpy):
    """PyBullet's and ROS's convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _quat(R) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, dtype=float).reshape(9))
    return q


def _v(x) -> str:
    return " ".join(f"{float(v):.10g}" for v in np.ravel(x))


def _anchor_rotation(side) -> np.ndarray:
    """The anchor link's frame: z runs outwards along y (-y for the left lace)."""
    a = -side * math.pi / 2
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def scene_xml(scene, eng: MuJoCoSettings) -> str:
    """The MJCF model of `scene`. Static geoms (shoe, connector, anchors) collide only with moving ones."""
    sh, la, co, g, c = scene.shoe, scene.lace, scene.connector, scene.gripper, scene.controller
    static = 'contype="2" conaffinity="0"'
    moving = 'contype="1" conaffinity="3"'
    L, r = la.link_lengths, la.radius
    rng = f'range="{-la.joint_limit:.10g} {la.joint_limit:.10g}"' if la.joint_limit < math.pi else 'limited="false"'

    def lace(side, name, rgba):
        R = _anchor_rotation(side)
        head = (f'<body name="{name}_lace0" mocap="true" pos="{_v([0, side * la.anchor_y, la.anchor_z])}" '
                f'quat="{_v(_quat(R))}"><geom name="{name}_lace0" type="capsule" fromto="0 0 0 0 0 {L[0]:.10g}" '
                f'size="{r:.10g}" mass="{la.link_mass:.10g}" friction="{la.friction:.10g} 0.005 0.0001" '
                f'rgba="{rgba}" {static}/>')
        body, tail = head, "</body>"
        for i in range(1, len(L)):
            body += (f'<body name="{name}_lace{i}" pos="0 0 {L[i - 1]:.10g}">'
                     f'<joint name="{name}_lace{i}_x" axis="1 0 0" {rng}/>'
                     f'<joint name="{name}_lace{i}_y" axis="0 1 0" {rng}/>'
                     f'<geom name="{name}_lace{i}" type="capsule" fromto="0 0 0 0 0 {L[i]:.10g}" size="{r:.10g}" '
                     f'mass="{la.link_mass:.10g}" friction="{la.friction:.10g} 0.005 0.0001" rgba="{rgba}" {moving}/>')
            tail += "</body>"
        return body + tail

    bx, by, bz = (0.5 * v for v in g.body_size)
    fx, fy, fz = (0.5 * v for v in g.finger_size)
    kx, ky, kz = (0.5 * v for v in g.block_size)
    vf, vb = fx * fy * fz, kx * ky * kz

    def gripper(name, position, rpy, rgba):
        q = _v(_quat(_rpy_matrix(rpy)))
        gc = 1 if c.gravity_compensation else 0
        fingers = ""
        for k, sign in enumerate((-1.0, 1.0)):
            fingers += (
                f'<body name="{name}_finger{k}" quat="{q}" gravcomp="{gc}">'
                f'<joint name="{name}_finger{k}" type="slide" axis="{sign:g} 0 0" '
                f'range="0 {0.5 * g.max_width:.10g}"/>'
                f'<geom type="box" size="{_v([fx, fy, fz])}" pos="{_v([sign * fx, by + fy, 0])}" '
                f'mass="{g.finger_mass * vf / (vf + vb):.10g}" rgba="{_v(palette.FINGER)}" '
                f'friction="{g.friction:.10g} 0.005 0.0001" {moving}/>'
                f'<geom type="box" size="{_v([kx, ky, kz])}" '
                f'pos="{_v([sign * (kx - g.block_inset), by + 2 * fy - ky, 0])}" '
                f'mass="{g.finger_mass * vb / (vf + vb):.10g}" rgba="{_v(palette.FINGER)}" '
                f'friction="{g.friction:.10g} 0.005 0.0001" {moving}/>'
                f'</body>')
        joints = "".join(f'<joint name="{name}_{kind}{ax}" type="{"slide" if kind == "p" else "hinge"}" '
                         f'axis="{_v(np.eye(3)[i])}" limited="false"/>'
                         for kind in ("p", "r") for i, ax in enumerate("xyz"))
        return (f'<body name="{name}_gripper" pos="{_v(position)}" gravcomp="{gc}">'
                f'{joints}<site name="{name}_grip" quat="{q}"/>'
                f'<geom type="box" size="{_v([bx, by, bz])}" quat="{q}" mass="{g.body_mass:.10g}" rgba="{rgba}" '
                f'friction="{g.friction:.10g} 0.005 0.0001" {moving}/>'
                f'{fingers}</body>')

    def servo(joint, kp, kd, limit):
        return (f'<general joint="{joint}" gainprm="{kp:.10g}" biastype="affine" biasprm="0 {-kp:.10g} {-kd:.10g}" '
                f'forcelimited="true" forcerange="{-limit:.10g} {limit:.10g}"/>')

    actuators = ""
    for name in NAMES:
        for ax in "xyz":
            actuators += servo(f"{name}_p{ax}", c.kp, c.kd, c.force_limit)
        for ax in "xyz":
            actuators += servo(f"{name}_r{ax}", c.kp_rot, c.kd_rot, c.torque_limit)
        for k in (0, 1):
            actuators += servo(f"{name}_finger{k}", eng.finger_kp, eng.finger_kd, c.finger_force_limit)
    gpos = (g.left_position, g.right_position)
    grpy = (g.left_rpy, g.right_rpy)
    solver = f'solver="{eng.solver}" iterations="{scene.sim.solver_iterations}"'
    connector = f'friction="{co.friction:.10g} 0.005 0.0001" rgba="{_v(palette.CONNECTOR)}" {static}'
    return f"""<mujoco model="lacectl-shoe">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{eng.timestep:.10g}" gravity="0 0 {scene.sim.gravity:.10g}" integrator="{eng.integrator}"
          cone="{eng.cone}" impratio="{eng.impratio:.10g}" {solver}
          tolerance="{eng.tolerance:.10g}"/>
  <size memory="64M"/>
  <asset><texture type="skybox" builtin="flat" rgb1="1 1 1" rgb2="1 1 1" width="8" height="8"/></asset>
  <visual><global offwidth="1280" offheight="960"/><headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/></visual>
  <default>
    <geom condim="{int(eng.condim)}" solref="{_v(eng.solref)}" solimp="{_v(eng.solimp)}" margin="{eng.margin:.10g}"/>
    <joint damping="{la.joint_damping:.10g}" armature="{eng.armature:.10g}"/>
  </default>
  <worldbody>
    <light pos="1 0.5 2" dir="-0.4 -0.2 -1" directional="true"/>
    <geom name="shoe" type="cylinder" size="{sh.radius:.10g} {0.5 * sh.length:.10g}" pos="{_v(sh.center)}"
          euler="0 {math.pi / 2:.10g} 0" friction="{sh.friction:.10g} 0.005 0.0001" rgba="{_v(palette.SHOE)}" {static}/>
    <geom name="connector" type="cylinder" size="{co.radius:.10g} {la.anchor_y:.10g}" pos="0 0 {la.anchor_z:.10g}"
          euler="{math.pi / 2:.10g} 0 0" {connector}/>
    {''.join(lace(s, n, _v(palette.LACE[n])) for s, n in zip(SIDES, NAMES))}
    {''.join(gripper(n, p, q, _v(palette.GRIPPER[n])) for n, p, q in zip(NAMES, gpos, grpy))}
  </worldbody>
  <contact>{''.join(f'<exclude body1="{n}_finger0" body2="{n}_finger1"/>' for n in NAMES)}</contact>
  <actuator>{actuators}</actuator>
</mujoco>"""


def _offscreen_renderer(model, width, height):
    """mujoco.Renderer; without a display on EGL, even where mujoco was imported before MUJOCO_GL was set."""
    gl_context = inspect.getmodule(mujoco.Renderer).gl_context
    chosen = getattr(gl_context, "GLContext", None)
    if not os.environ.get("DISPLAY") and getattr(chosen, "__module__", "").startswith("mujoco.glfw"):
        from mujoco.egl import GLContext      # glfw needs a display: a failed try cannot be retried
        gl_context.GLContext = GLContext
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as e:   # no OpenGL at all: say which setting to change
        raise RuntimeError(f"MuJoCo cannot render offscreen (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {e}; "
                           f"try MUJOCO_GL=egl or osmesa") from e


class MuJoCoShoeSystem(ShoeSystem):
    """ShoeSystem on MuJoCo. `scene.backend['mujoco']` may override MuJoCoSettings' defaults."""
    # MuJoCo's XML parser nests elements at most 500 deep: <mujoco>, <worldbody>, the lace's bodies one inside the
    # next, and the last body's joints and geom (measured: 496 links parse, 497 do not); beyond the scene's own 128
    max_links_per_lace = 496
    max_links_why = "MuJoCo's XML parser nests the lace's bodies at most 496 deep"

    def __init__(self, scene):
        self.engine = engine_settings(scene)
        super().__init__(scene, self.engine.timestep, "scene.backend.mujoco.timestep")
        self.model = mujoco.MjModel.from_xml_string(scene_xml(scene, self.engine))
        # a bad acceleration leaves the state as it is (reported as divergence), not silently reset
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(self.model)
        self._index()
        self._renderers = {}
        self._time = 0.0
        self.reset()

    def _index(self):
        m = self.model
        bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        jadr = lambda n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]  # noqa: E731
        dadr = lambda n: m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]  # noqa: E731
        n = len(self.scene.lace.link_lengths)
        self._lace_bodies = [np.array([bid(f"{s}_lace{i}") for i in range(n)]) for s in NAMES]
        self._mocap = [m.body_mocapid[b[0]] for b in self._lace_bodies]
        self._lace_qpos = [np.array([jadr(f"{s}_lace{i}_{a}") for i in range(1, n) for a in "xy"], dtype=int)
                           for s in NAMES]
        self._lace_dof = [np.array([dadr(f"{s}_lace{i}_{a}") for i in range(1, n) for a in "xy"], dtype=int)
                          for s in NAMES]
        self._grip_qpos = [[int(jadr(f"{s}_{k}{a}")) for k in "pr" for a in "xyz"] for s in NAMES]
        self._grip_dof = np.array([[dadr(f"{s}_p{a}") for a in "xyz"] for s in NAMES])
        self._finger_qpos = [np.array([jadr(f"{s}_finger{k}") for k in (0, 1)]) for s in NAMES]
        self._sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{s}_grip") for s in NAMES]
        grippers = [bid(f"{s}_gripper") for s in NAMES]
        self._body_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "world" for b in range(m.nbody)]
        for side, s in enumerate(NAMES):
            self._body_names[grippers[side]] = f"{s} gripper"
            for i, b in enumerate(self._lace_bodies[side]):
                self._body_names[b] = f"{s} lace link {i}"
        c = self.scene.controller
        self._ki_over_kp = [c.ki / c.kp if c.kp else 0.0] * 3 + [c.ki_rot / c.kp_rot if c.kp_rot else 0.0] * 3
        # geom -> 1 + 2 * part + side: part 0 gripper, 1 lace; 0 for shoe and connector
        owner = np.zeros(m.ngeom, dtype=int)
        for gi in range(m.ngeom):
            b = m.geom_bodyid[gi]
            for side in (0, 1):
                if b in self._lace_bodies[side]:
                    owner[gi] = 3 + side
                elif b == grippers[side] or m.body_parentid[b] == grippers[side]:
                    owner[gi] = 1 + side
        self._geom_owner = owner
        # 5 * owner + owner -> the [gripper, lace] entry of gripper_lace_forces flattened, -1 for other pairs
        slot = np.full((5, 5), -1, dtype=int)
        for g in (0, 1):
            for lace in (0, 1):
                slot[1 + g, 3 + lace] = slot[3 + lace, 1 + g] = 2 * g + lace
        self._pair_slot = slot.reshape(-1)
        self._pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._all_lace_qpos = np.concatenate(self._lace_qpos)
        self._start = [[float(v) for v in p] for p in (self.scene.gripper.left_position,
                                                      self.scene.gripper.right_position)]
        self._grip_R = [_rpy_matrix(r) for r in (self.scene.gripper.left_rpy, self.scene.gripper.right_rpy)]
        self._spec = mujoco.mjtState.mjSTATE_INTEGRATION

    # --- ShoeSystem ----------------------------------------------------------------
    @property
    def info(self) -> SystemInfo:
        extras = dataclasses.asdict(self.engine)
        del extras["timestep"]
        return SystemInfo("mujoco", mujoco.__version__, self.dt, extras=extras)

    # --- engine hooks --------------------------------------------------------------
    def restore_world(self):
        mujoco.mj_resetData(self.model, self.data)

    def place_lace(self, arm, offsets, rest):
        d, la, side = self.data, self.scene.lace, SIDES[arm]
        R = _rpy_matrix(offsets[3:]) @ _anchor_rotation(side)
        d.mocap_pos[self._mocap[arm]] = np.array([0.0, side * la.anchor_y, la.anchor_z]) + offsets[:3]
        d.mocap_quat[self._mocap[arm]] = _quat(R)
        d.qpos[self._lace_qpos[arm]] = (hanging_angles(R, len(la.link_lengths)) if rest is None
                                        else angles_towards(R, rest.directions, rest.bounds))

    def lace_joint_positions(self, arm):
        return self.data.qpos[self._lace_qpos[arm]].copy()

    def joint_excess(self):
        limit = self.scene.lace.joint_limit       # one gather of both laces' joints: it runs every update
        return 0.0 if limit >= math.pi else max(0.0, float(np.abs(self.data.qpos[self._all_lace_qpos]).max()) - limit)

    def scale_lace_velocities(self, factor):
        for dofs in self._lace_dof:
            self.data.qvel[dofs] *= factor

    def place_grippers(self):
        w = self.scene.gripper.start_width
        for arm in (0, 1):
            self.data.qpos[self._finger_qpos[arm]] = 0.5 * w
        self.integrals = [[0.0] * 6, [0.0] * 6]
        self._apply_controls(integrate=False)
        mujoco.mj_forward(self.model, self.data)

    def begin_run(self):
        self._last_x = self.data.xpos.copy()

    def apply_setpoints(self):
        self._apply_controls()

    def advance(self, steps):
        mujoco.mj_step(self.model, self.data, nstep=steps)
        self._time += steps * self.dt

    def gripper_speeds_squared(self):
        v = self.data.qvel[self._grip_dof]
        return (v * v).sum(axis=1).tolist()

    def divergence_screen(self, interval):
        return self._runaway(interval)

    def _apply_controls(self, integrate=True):
        """Setpoints into the PD actuators' targets, plus the PID's integral term as a target offset.
        Plain floats: it runs every update, where numpy's per-call overhead would show."""
        qpos, period, gain = self.data.qpos, self.scene.controller.update_period, self._ki_over_kp
        ctrl = []
        for arm, sp in enumerate(self.setpoints):
            cur, start, acc = sp.current, self._start[arm], self.integrals[arm]
            target = [cur[0] - start[0], cur[1] - start[1], cur[2] - start[2]]
            if integrate:
                q = [float(qpos[i]) for i in self._grip_qpos[arm]]
                for k in range(6):   # rotations are held at 0
                    acc[k] += ((target[k] if k < 3 else 0.0) - q[k]) * period
            ctrl += [target[k] + acc[k] * gain[k] for k in range(3)]
            ctrl += [acc[k] * gain[k] for k in range(3, 6)] + [0.5 * cur[3]] * 2
        self.data.ctrl[:] = ctrl     # per arm: px py pz rx ry rz finger0 finger1

    def _runaway(self, interval: float) -> str:
        """Every update, cheaply: watched bodies' average speed over the last `interval` s below
        sim.max_speed. NaN fails the comparison too, and a reset after a MuJoCo warning is a jump."""
        x = self.data.xpos.copy()           # every body; the static ones never move
        if self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            return self.divergence()
        dx = x - self._last_x
        step = np.einsum("ij,ij->i", dx, dx)
        self._last_x = x
        worst = step.max()
        if worst < (self.scene.sim.max_speed * interval) ** 2:
            return ""
        return self.divergence() or (f"{self._body_names[int(np.argmax(step))]} diverged: "
                                      f"speed {math.sqrt(worst) / interval:.3g} m/s")

    def divergence(self) -> str:
        """MuJoCo's own warnings, a finite state, links still joined (what a run ends on)."""
        d = self.data
        for w, what in WARNINGS.items():
            if d.warning[w].number:
                return f"MuJoCo warning: {what} (at dof {d.warning[w].lastinfo})"
        if not math.isfinite(float(d.qvel @ d.qvel) + float(d.qpos @ d.qpos)):
            return "state is not finite"
        return self.lace_defect()

    def lace_links(self, lace):
        b = self._lace_bodies[0 if lace == "left" else 1]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(-1, 3, 3).copy()

    def gripper_state(self):
        d = self.data
        pos = np.array([d.site_xpos[s] for s in self._sites])
        rot = np.array([d.site_xmat[s].reshape(3, 3) for s in self._sites])
        widths = np.array([d.qpos[f].sum() for f in self._finger_qpos])
        targets = np.array([sp.goal for sp in self.setpoints])
        return pos, rot, widths, targets

    def contacts(self) -> int:
        return int(self.data.ncon)

    def gripper_lace_contacts(self):
        out = np.zeros((2, 2), dtype=bool)
        n = self.data.ncon
        if n:
            owners = self._geom_owner[self.data.contact.geom[:n]]
            for a, b in owners:
                lo, hi = min(a, b), max(a, b)
                if lo in (1, 2) and hi in (3, 4):
                    out[lo - 1, hi - 3] = True
        return out

    def gripper_lace_forces(self):
        """From the constraint forces (it runs every control update): a contact's normal force is its one
        normal row on elliptic cones, and the sum of its 2 (condim - 1) pyramid edges on pyramidal ones
        (what mj_contactForce computes, contact by contact: tested equal)."""
        d = self.data
        if not d.ncon:
            return np.zeros((2, 2))
        c = d.contact
        pair = self._pair_slot[self._geom_owner[c.geom1] * 5 + self._geom_owner[c.geom2]]
        adr = c.efc_address
        sel = (pair >= 0) & (adr >= 0)
        if not sel.any():
            return np.zeros((2, 2))
        pair, adr, dim = pair[sel], adr[sel], c.dim[sel]
        rows = 2 * dim - 2 if self._pyramidal else np.ones_like(dim)    # condim 1: one row either way
        rows[dim == 1] = 1
        force = (d.efc_force[adr[:, None] + np.arange(rows[0])].sum(axis=1) if (rows == rows[0]).all()
                 else np.array([d.efc_force[a:a + r].sum() for a, r in zip(adr, rows)]))
        return np.bincount(pair, weights=force, minlength=4).reshape(2, 2)

    def penetration(self) -> float:
        n = self.data.ncon
        return max(0.0, -float(self.data.contact.dist[:n].min())) if n else 0.0

    def save_state(self):
        """A branch point: MuJoCo's whole integration state (warm start included) and the controllers',
        so a restore continues bitwise as the run that went on from here."""
        state = np.empty(mujoco.mj_stateSize(self.model, self._spec))
        mujoco.mj_getState(self.model, self.data, state, self._spec)
        return (state, self._time, [sp.state() for sp in self.setpoints], [list(i) for i in self.integrals])

    def restore_state(self, state) -> None:
        s, t, sps, integrals = state
        mujoco.mj_setState(self.model, self.data, s, self._spec)
        mujoco.mj_forward(self.model, self.data)
        self._time = t
        for sp, st in zip(self.setpoints, sps):
            sp.set_state(st)
        self.integrals = [list(i) for i in integrals]

    def render(self, width=640, height=480, camera=None) -> np.ndarray:
        cam = {**DEFAULT_CAMERA, **(camera or {})}
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = _offscreen_renderer(self.model, width, height)
        v = mujoco.MjvCamera()
        v.lookat[:] = cam["target"]
        v.distance, v.azimuth, v.elevation = cam["distance"], cam["yaw"] + 90.0, cam["pitch"]  # PyBullet's yaw
        r = self._renderers[key]
        r.update_scene(self.data, camera=v)
        return r.render().copy()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers = {}
