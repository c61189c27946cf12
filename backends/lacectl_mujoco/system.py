"""The shoe scene in MuJoCo, built from the same SceneConfig as every backend.

Laces are chains of capsules, two hinges per link (x then y: no twist, no
stretch); MuJoCo's parent filter keeps adjacent links from colliding, every
other pair collides. Each lace's anchor link is a mocap body, so an initial
condition moves it without touching the model. Grippers are floating bodies on
three slides and three hinges; the thesis's spatial PID is MuJoCo's own PD
actuators on those joints (integrated implicitly, see docs/scene-model.md), its
small integral term MuJoCo's own `mujoco.pid` actuator plugin beside them; only
the setpoint generator runs in Python, every `controller.update_period`. Without
a callback a move runs in windows of updates (run_updates): the physics steps in
C while every check of the control flow is read afterwards from sensors, the
same values update by update; a window with anything the checks would stop on is
replayed and handed to the control flow to judge one update at a time.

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
from lacectl.sim.lace_geometry import angles_towards, hanging_angles, rpy_matrix  # noqa: E402
from lacectl.sim import palette  # noqa: E402
from lacectl.sim.arm_drive import ROTOR_INERTIA, SERVO_KP, SERVO_KV  # noqa: E402
from lacectl.sim.system import DEFAULT_CAMERA, SIDES, ShoeSystem, SystemInfo  # noqa: E402
NAMES = ("left", "right")
# control updates a window runs in MuJoCo before its checks are read (run_updates): the checks' numpy calls cost
# about 0.3 ms a window, so Python took 17 % of a full demonstration's wall time at 64 and 13 % at 256
WINDOW = 256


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
    jacobian: str = choice("dense", ("dense", "sparse", "auto"),
                           doc="the constraint Jacobian's layout; the same physics, dense about 1.8x faster here")
    tolerance: float = number(1e-8, 0, 1.0, doc="the solver stops once its cost improves less (0: never early)")
    solref: tuple = numbers((0.02, 1.0), 2, 0, 10.0, lo_open=True,
                            doc="contact time constant [s], at least 2 x timestep, and damping ratio (MuJoCo's)")
    solimp: tuple = numbers((0.9, 0.95, 0.001), 3, 0, 1.0, doc="dmin, dmax, width [m]")
    margin: float = number(0.0, 0, REACH, doc="m")
    condim: int = choice(3, (1, 3, 4, 6), doc="contact dimensions: frictionless, sliding, + torsional, + rolling")
    armature: float = number(1e-3, 0, MAX_MASS, doc="kg m^2 on each lace hinge: 1e-3 keeps the tips within their "
                             "limits (docs/scene-model.md)")
    limit_solref: tuple = numbers((0.01, 1.0), 2, 0, 10.0, lo_open=True,
                                  doc="the lace joint limits' time constant [s], at least 2 x timestep, and damping "
                                      "ratio: stiffer than contacts, so a pulled lace stays near its limits")
    limit_solimp: tuple = numbers((0.99, 0.999, 0.001), 3, 0, 1.0, doc="the lace joint limits' dmin, dmax, width [rad]")
    finger_kp: float = number(4000.0, 0, MAX_GAIN, doc="N/m, the original's finger PD")
    finger_kd: float = number(5.0, 0, MAX_GAIN, doc="N s/m")


WARNINGS = {mujoco.mjtWarning.mjWARN_BADQACC: "bad acceleration (unstable)",
            mujoco.mjtWarning.mjWARN_BADQPOS: "bad position", mujoco.mjtWarning.mjWARN_BADQVEL: "bad velocity",
            mujoco.mjtWarning.mjWARN_CONTACTFULL: "contact buffer full",
            mujoco.mjtWarning.mjWARN_CNSTRFULL: "constraint buffer full"}


def engine_settings(scene) -> MuJoCoSettings:
    """The scene's MuJoCo settings (lacectl.sim.scene.backend_settings), the timestep resolved; a ConfigError for a
    contact or joint-limit time constant under two timesteps (where MuJoCo would quietly raise it to that)."""
    eng = backend_settings(scene, "mujoco", MuJoCoSettings, timestep=scene.sim.timestep)
    for name in ("solref", "limit_solref"):
        if getattr(eng, name)[0] < 2 * eng.timestep:
            raise ConfigError(f"scene.backend.mujoco.{name} = {list(getattr(eng, name))!r}: the time constant must "
                              f"be >= 2 x timestep = {2 * eng.timestep}")
    return eng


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
    rng = (f'range="{-la.joint_limit:.10g} {la.joint_limit:.10g}" solreflimit="{_v(eng.limit_solref)}" '
           f'solimplimit="{_v(eng.limit_solimp)}"' if la.joint_limit < math.pi else 'limited="false"')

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
        q = _v(_quat(rpy_matrix(rpy)))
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

    actuators, pid = "", ""
    held = scene.robot.kind != "floating"      # an arm carries the gripper: its pose servos are off (gains 0)
    for name in NAMES:
        for ax in "xyz":
            actuators += servo(f"{name}_p{ax}", 0.0 if held else c.kp, 0.0 if held else c.kd, c.force_limit)
        for ax in "xyz":
            actuators += servo(f"{name}_r{ax}", 0.0 if held else c.kp_rot, 0.0 if held else c.kd_rot,
                               c.torque_limit)
        for k in (0, 1):
            actuators += servo(f"{name}_finger{k}", eng.finger_kp, eng.finger_kd, c.finger_force_limit)
    for name, kind, ax in integral_joints(scene):      # the PID's integral term: ki * the integral of (target - q)
        ki = c.ki if kind == "p" else c.ki_rot
        pid += f'<instance name="{name}_i{kind}{ax}"><config key="ki" value="{ki:.10g}"/></instance>'
        actuators += (f'<plugin joint="{name}_{kind}{ax}" plugin="mujoco.pid" instance="{name}_i{kind}{ax}" '
                      f'actdim="1"/>')
    extension = f'<extension><plugin plugin="mujoco.pid">{pid}</plugin></extension>' if pid else ""
    gpos = (g.left_position, g.right_position)
    grpy = (g.left_rpy, g.right_rpy)
    solver = f'solver="{eng.solver}" iterations="{scene.sim.solver_iterations}" jacobian="{eng.jacobian}"'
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
  {extension}
  <sensor>{sensors(scene)}</sensor>
</mujoco>"""


def integral_joints(scene):
    """(arm, 'p' or 'r', axis) of each gripper joint with an integral term: the plugin actuators, in ctrl order
    (none where arms carry the grippers)."""
    controller = scene.controller
    if scene.robot.kind != "floating":
        return []
    return [(name, kind, ax) for name in NAMES for kind, ki in (("p", controller.ki), ("r", controller.ki_rot))
            if ki for ax in "xyz"]


# contact points per gripper-lace pair the window's sensors report (a window with more is judged update by update)
PAIR_CONTACTS = 16


def sensors(scene) -> str:
    """What a window of updates reads per update, computed by MuJoCo in each step, in this order: the number of
    contacts; per [gripper, lace] pair its first PAIR_CONTACTS contacts (found, then the force in the contact
    frame, normal first); the position of every body that moves."""
    out = '<contact name="contacts" data="found" num="1"/>'
    for g in NAMES:
        for lace in NAMES:
            out += (f'<contact name="{g}_{lace}" subtree1="{g}_gripper" subtree2="{lace}_lace0" data="found force" '
                    f'reduce="none" num="{PAIR_CONTACTS}"/>')
    bodies = [f"{s}_lace{i}" for s in NAMES for i in range(1, len(scene.lace.link_lengths))]
    bodies += [f"{s}_{part}" for s in NAMES for part in ("gripper", "finger0", "finger1")]
    return out + "".join(f'<framepos name="x_{b}" objtype="xbody" objname="{b}"/>' for b in bodies)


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


# the arms' joint servos (scene.robot.kind: iiwa): MuJoCo position actuators with lacectl.sim.arm_drive's gains and
# rotor inertia; the arms' weight compensated, as the robot's controller does
ARM_RGBA = "0.95 0.45 0.1 1"


def with_arms(xml: str, arms, eng) -> mujoco.MjModel:
    """The scene's model with two arms (lacectl.sim.arm_drive.ArmDrive's model, its URDF read by MuJoCo's own
    parser) on their bases, each gripper welded to its arm's last link. The arms collide with the laces, the shoe
    and each other, not with themselves or their own gripper."""
    spec = mujoco.MjSpec.from_string(xml)
    model = arms.arm
    for side, name in enumerate(NAMES):
        arm = mujoco.MjSpec.from_file(str(model.urdf))
        for mesh in arm.meshes:        # the URDF names its meshes relative to itself
            mesh.file = str(model.urdf.parent / mesh.file)
        base = model.bases[name]
        h = 0.5 * base[2, 3]
        if h > 0:
            spec.worldbody.add_geom(name=f"{name}_pedestal", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, h],
                                    pos=[base[0, 3], base[1, 3], h], rgba=[float(v) for v in palette.CONNECTOR],
                                    contype=2, conaffinity=0)
        frame = spec.worldbody.add_frame(pos=base[:3, 3], quat=_quat(base[:3, :3]))
        root = frame.attach_body(arm.worldbody.first_body(), f"{name}_arm_", "")
        bodies, b = [], root
        while b is not None:
            bodies.append(b)
            b.gravcomp = 1.0
            for g in b.geoms:
                g.contype, g.conaffinity, g.rgba = 1, 3, [float(v) for v in ARM_RGBA.split()]
            for j in b.joints:
                j.armature = ROTOR_INERTIA       # the URDF's joint damping (0.5 N m s/rad) stays
                act = spec.add_actuator(name=f"{j.name}_servo", target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
                act.gainprm[0] = SERVO_KP
                act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
                act.biasprm[:3] = [0.0, -SERVO_KP, -SERVO_KV]
                torque = float(model.max_torque[len(bodies) - 2])
                act.forcelimited, act.forcerange = 1, [-torque, torque]
            b = b.bodies[0] if len(b.bodies) else None
        # within an arm no pair collides: MuJoCo's parent filter leaves out the base (fixed to the world) and link 1
        for i, a in enumerate(bodies):
            for c in bodies[i + 1 if i == 0 else i + 2:]:
                spec.add_exclude(bodyname1=a.name, bodyname2=c.name)
            if i >= len(bodies) - 2:
                for part in ("gripper", "finger0", "finger1"):
                    spec.add_exclude(bodyname1=a.name, bodyname2=f"{name}_{part}")
        # the gripper body (its frame the world's at the start, the fingers turned by its rpy) in the last link's
        R = rpy_matrix(arms.scene.gripper.left_rpy if side == 0 else arms.scene.gripper.right_rpy)
        F = model.flange_to_gripper()
        weld = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                                 name1=bodies[-1].name, name2=f"{name}_gripper")
        weld.data[0:3] = [0.0, 0.0, 0.0]     # the anchor, on body2 (MjSpec does not start it at 0)
        weld.data[3:6] = F[:3, 3]
        weld.data[6:10] = _quat(F[:3, :3] @ R.T)
        weld.data[10] = 1.0
        weld.solref = [2 * eng.timestep, 1.0]
    return spec.compile()


class MuJoCoShoeSystem(ShoeSystem):
    """ShoeSystem on MuJoCo. `scene.backend['mujoco']` may override MuJoCoSettings' defaults. With arms
    (scene.robot.kind: iiwa) each gripper is welded to an arm's last link (with_arms) and the arms' position servos
    track the differential IK's commands (lacectl.sim.arm_drive), every update in Python."""
    robots = ("floating", "iiwa")
    # MuJoCo's XML parser nests elements at most 500 deep: <mujoco>, <worldbody>, the lace's bodies one inside the
    # next, and the last body's joints and geom (measured: 496 links parse, 497 do not); beyond the scene's own 128
    max_links_per_lace = 496
    max_links_why = "MuJoCo's XML parser nests the lace's bodies at most 496 deep"

    def __init__(self, scene):
        self.engine = engine_settings(scene)
        super().__init__(scene, self.engine.timestep, "scene.backend.mujoco.timestep")
        xml = scene_xml(scene, self.engine)
        self.model = (mujoco.MjModel.from_xml_string(xml) if self.arms is None
                      else with_arms(xml, self.arms, self.engine))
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
        # ctrl per arm: px py pz rx ry rz finger0 finger1 (the PD servos), then the integral terms' targets
        # per integral term, the servo ctrl whose target it shares (-1: a rotation, target 0)
        self._integral_src = [8 * NAMES.index(n) + "xyz".index(ax) if kind == "p" else -1
                              for n, kind, ax in integral_joints(self.scene)]
        self._all_lace_dof = np.concatenate(self._lace_dof)
        self._arm_qpos = np.array([jadr(f"{s}_arm_{j.name}") for s in NAMES for j in self.arms.arm.joints]
                                  if self.arms is not None else [], dtype=int)
        # a window's servo targets from its setpoint rows (left x y z w, right x y z w), as apply_setpoints sets them
        self._ctrl_position, self._setpoint_position = [0, 1, 2, 8, 9, 10], [0, 1, 2, 4, 5, 6]
        self._ctrl_width, self._setpoint_width = [6, 7, 14, 15], [3, 3, 7, 7]
        self._ctrl_integral = [16 + i for i, src in enumerate(self._integral_src) if src >= 0]
        self._integral_from = [src for src in self._integral_src if src >= 0]
        adr = lambda n: int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, n)])  # noqa: E731
        pairs = [adr(f"{g}_{lace}") for g in NAMES for lace in NAMES]
        self._sensor_pairs = np.array(pairs)[:, None] + 4 * np.arange(PAIR_CONTACTS)     # (4, PAIR_CONTACTS)
        first = adr(f"x_{NAMES[0]}_lace1")
        self._sensor_x = slice(first, m.nsensordata)
        self._moving_bodies = np.array([m.sensor_objid[i] for i in range(m.nsensor) if m.sensor_adr[i] >= first])
        self._window_rows = (np.empty((WINDOW, m.nsensordata)), np.empty((WINDOW, m.nq)))
        self._bad_acc = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]     # read at every update of a window
        self._warnings = [self.data.warning[w] for w in WARNINGS]              # views: read at every window
        self._window_state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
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
        self._grip_R = [rpy_matrix(r) for r in (self.scene.gripper.left_rpy, self.scene.gripper.right_rpy)]
        self._spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._start_flat = np.array([v for p in self._start for v in p])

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
        R = rpy_matrix(offsets[3:]) @ _anchor_rotation(side)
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
        self.data.qvel[self._all_lace_dof] *= factor

    def place_grippers(self):
        w = self.scene.gripper.start_width
        for arm in (0, 1):
            self.data.qpos[self._finger_qpos[arm]] = 0.5 * w
        if self.arms is not None:
            self.arms.reset()
            self.data.qpos[self._arm_qpos] = self.arms.start.reshape(-1)
        self.data.act[:] = 0.0          # the integral terms
        self.apply_setpoints()
        mujoco.mj_forward(self.model, self.data)

    def begin_run(self):
        self._last_x = self.data.xpos.copy()

    def apply_setpoints(self):
        """Setpoints into the PD servos' targets, then the integral terms' (the same target; 0 for rotations).
        Plain floats: it runs every update, where numpy's per-call overhead would show."""
        (a, b), (sa, sb) = (sp.current for sp in self.setpoints), self._start
        t = [a[0] - sa[0], a[1] - sa[1], a[2] - sa[2], 0.0, 0.0, 0.0, 0.5 * a[3], 0.5 * a[3],
             b[0] - sb[0], b[1] - sb[1], b[2] - sb[2], 0.0, 0.0, 0.0, 0.5 * b[3], 0.5 * b[3]]
        if self.arms is None:
            self.data.ctrl[:] = t + [t[i] if i >= 0 else 0.0 for i in self._integral_src]
            return
        q, _ = self.arms.command(self.setpoints)
        self.data.ctrl[:] = t + q.reshape(-1).tolist()

    def advance(self, steps):
        mujoco.mj_step(self.model, self.data, nstep=steps)
        self._time += steps * self.dt

    def gripper_speeds_squared(self):
        v = self.data.qvel[self._grip_dof]
        return (v * v).sum(axis=1).tolist()

    def divergence_screen(self, interval):
        return self._runaway(interval)

    def run_updates(self, run, k):
        """Up to WINDOW control updates from `k` in MuJoCo: per update the setpoints, the servos' targets, the
        damping and the settle check as the control flow has them, and mj_step; the sensors and joint positions each
        update's checks read are kept, and read afterwards in one pass (_first_to_judge) for what update() reads
        one at a time: the contacts, the divergence screen, gripper-lace forces, joint excess. Where the screen
        would fire (a body too fast, a state not finite, a MuJoCo warning) or a sensor is full, the window is run
        again from its start up to that update, bitwise as before, and the control flow judges it."""
        d = self.data
        if self._warned() or (k and self._first_to_judge(d.sensordata[None], run.interval, k) == 0):
            return None, k, 1               # what this update reads was computed before the window
        n = min(WINDOW, run.updates - k)
        mujoco.mj_getState(self.model, d, self._window_state, self._spec)
        start = (self._time, [sp.state() for sp in self.setpoints])
        rows, settled = self._window(run, k, n, start)
        S, Q = (a[:rows] for a in self._window_rows)
        first = max(k, 1)                   # the update row 0 is of
        bad = self._first_to_judge(S, run.interval, k)
        self._take_peaks(run.res, S[:bad], Q[:bad])
        if bad == rows:
            return (run.end(self.divergence(), settled=True), first + rows, 0) if settled else (None, k + n, 0)
        warned = self._warned()
        self._replay(run, k, first + bad, start)
        return None, first + bad, (n - (first + bad - k)) if warned else 1

    def _window(self, run, k, n, start) -> tuple[int, bool]:
        """Updates k to k + n - 1, each as update() and advance() but for the checks, whose inputs are kept as rows
        (sensors, joint positions); ends early where the run settles (that update's checks kept) or MuJoCo warns of
        a bad acceleration. Returns the rows kept and whether it settled. The servo targets of the updates while a
        setpoint moves are computed first, in one pass (_controls): inside the loop only MuJoCo's calls remain."""
        d, m, (S, Q) = self.data, self.model, self._window_rows
        C, arrived = self._controls(n)
        rows, bad_acc, step, dt, moving = 0, self._bad_acc, mujoco.mj_step, self.dt, len(C)
        ctrl, sensors, qpos = d.ctrl, d.sensordata, d.qpos       # views of MuJoCo's own arrays
        damp, settle, per, left = run.damp, run.stop_when_settled, run.per_update, run.n_steps - k * run.per_update
        t = self._time
        for j in range(n):
            if j < moving:
                ctrl[:] = C[j]
            if damp:
                self.scale_lace_velocities(run.damping)
            if j or k:
                S[rows] = sensors
                Q[rows] = qpos
                rows += 1
                if settle and j >= arrived and self.settled(run):
                    self._time = t
                    return rows, True
            steps = per if left >= per else left
            step(m, d, steps)
            left -= steps
            t += steps * dt
            if bad_acc.number:
                for sp, st in zip(self.setpoints, start[1]):      # as the loop would have left them: j + 1 updates
                    sp.set_state(st)
                    for _ in range(j + 1):
                        sp.update()
                break                       # never step on from a blown-up state: MuJoCo may not survive it
        self._time = t
        return rows, False

    def _controls(self, n) -> tuple[np.ndarray, int]:
        """The next (at most n) updates' setpoints, advanced as update() advances them, until both have arrived;
        their servo targets as apply_setpoints sets them, one row an update (the update they arrive in included);
        and the index of that update (n where they are still moving after all n)."""
        a, b = self.setpoints
        rows, arrived = [], n
        for j in range(n):
            a.update()
            b.update()
            rows.append(a.current + b.current)
            if a.current == a.goal and b.current == b.goal:
                arrived = j
                break
        P = np.array(rows)
        C = np.zeros((len(rows), self.model.nu))
        C[:, self._ctrl_position] = P[:, self._setpoint_position] - self._start_flat
        C[:, self._ctrl_width] = 0.5 * P[:, self._setpoint_width]
        C[:, self._ctrl_integral] = C[:, self._integral_from]
        return C, arrived

    def _targets(self, run) -> bool:
        """An update's setpoints, servo targets and damping, as update() has them; whether a setpoint still moves."""
        sps = self.setpoints
        for sp in sps:
            sp.update()
        self.apply_setpoints()
        if run.damp:
            self.scale_lace_velocities(run.damping)
        return not (sps[0].reached and sps[1].reached)

    def _step(self, run, u) -> None:
        steps = run.steps_at(u)
        mujoco.mj_step(self.model, self.data, nstep=steps)
        self._time += steps * self.dt

    def _replay(self, run, k, until, start) -> None:
        """Back to the window's start (`start`: time and setpoints; the engine's state saved) and through updates
        k to until - 1 again, bitwise as the first time: the state the control flow judges update `until` in."""
        d = self.data
        mujoco.mj_setState(self.model, d, self._window_state, self._spec)
        for w in WARNINGS:
            d.warning[w].number = 0         # none when the window began (checked on entry)
        self._time = start[0]
        for sp, st in zip(self.setpoints, start[1]):
            sp.set_state(st)
        for u in range(k, until):
            self._targets(run)
            self._step(run, u)

    def _warned(self) -> bool:
        return any(w.number for w in self._warnings)

    def _first_to_judge(self, S, interval, k) -> int:
        """The first of these updates' sensor rows S whose checks the control flow must make
        itself: a body faster than sim.max_speed (or not finite) against the row before (the first against the
        positions at the last check), a gripper-lace pair with more contacts than its sensor holds; where MuJoCo
        has warned, the first update whose step came in the window (the rest are judged one by one). len(S) if
        none."""
        rows = len(S)
        if not rows:
            return 0
        if self._warned():
            return 0 if k == 0 else min(1, rows)
        x = S[:, self._sensor_x].reshape(rows, -1, 3)
        last = self._last_x[self._moving_bodies][None]
        dx = np.diff(np.concatenate([last, x]), axis=0)
        sq = dx * dx
        worst = (sq[..., 0] + sq[..., 1] + sq[..., 2]).max(axis=1)     # as _runaway sums them
        full = S[:, self._sensor_pairs[:, 0]].max(axis=1) > PAIR_CONTACTS
        bad = ~(worst < (self.scene.sim.max_speed * interval) ** 2) | full
        return int(np.argmax(bad)) if bad.any() else rows

    def _take_peaks(self, res, S, Q) -> None:
        """The contacts, gripper-lace force and joint excess of these updates' rows into the run's peaks, as
        update() takes them one by one."""
        if not len(S):
            return
        res.max_contacts = max(res.max_contacts, int(S[:, 0].max()))
        force = S[:, self._sensor_pairs + 1].sum(axis=2)            # (rows, 4): normal forces summed per pair
        res.max_grip_force = max(res.max_grip_force, float(np.fmax.reduce(np.fmax.reduce(force, axis=1))))
        limit = self.scene.lace.joint_limit
        if limit < math.pi:
            excess = np.fmax(np.abs(Q[:, self._all_lace_qpos]).max(axis=1) - limit, 0.0)
            res.max_joint_excess = max(res.max_joint_excess, float(np.fmax.reduce(excess)))
        self._last_x = self._last_x.copy()
        self._last_x[self._moving_bodies] = S[-1, self._sensor_x].reshape(-1, 3)

    def _runaway(self, interval: float) -> str:
        """Every update, cheaply: watched bodies' average speed over the last `interval` s below
        sim.max_speed. NaN fails the comparison too, and a reset after a MuJoCo warning is a jump."""
        x = self.data.xpos.copy()           # every body; the static ones never move
        if self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            return self.divergence()
        dx = x - self._last_x
        sq = dx * dx
        step = sq[:, 0] + sq[:, 1] + sq[:, 2]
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
        """A branch point: a copy of MuJoCo's whole data (the solver's warm start, and the positions it last
        computed from, included) and the controllers', so a restore continues bitwise as the run that went on
        from here. (mj_setState and mj_forward would not: forward overwrites the warm start and recomputes the
        body positions at the new qpos, where a run that goes on still holds the last step's.)"""
        data = mujoco.MjData(self.model)
        mujoco.mj_copyData(data, self.model, self.data)
        return (data, self._time, [sp.state() for sp in self.setpoints],
                None if self.arms is None else self.arms.state())

    def restore_state(self, state) -> None:
        data, t, sps, arms = state
        mujoco.mj_copyData(self.data, self.model, data)
        self._time = t
        for sp, st in zip(self.setpoints, sps):
            sp.set_state(st)
        if arms is not None:
            self.arms.restore(arms)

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
