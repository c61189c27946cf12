"""The shoe scene in PyBullet: a shoe cylinder, two laces as Featherstone chains
(two revolute joints per link pair), a connector, and two floating parallel-jaw
grippers driven by lacectl's setpoint generator and spatial-force PID.

Each episode runs in a world built in its own DIRECT client: reset() builds a
new one once the current world has run, then restores its saved start. Engine
settings live in the scene's `backend: {pybullet: {...}}`, read as PyBulletSettings.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import sys
import typing
from dataclasses import dataclass

import numpy as np


@contextlib.contextmanager
def _silenced(fd: int):
    """File descriptor `fd` (1 stdout, 2 stderr) sent to /dev/null: Bullet's C code prints banners there."""
    (sys.stdout if fd == 1 else sys.stderr).flush()
    saved = os.dup(fd)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


with _silenced(2):        # 'pybullet build time: ...', once per process (every worker)
    import pybullet as pb
from pybullet_utils.bullet_client import BulletClient  # noqa: E402

from lacectl.errors import ConfigError  # noqa: E402
from lacectl.sim.gripper_control import SpatialPID, check_explicit_damping  # noqa: E402
from lacectl.sim.lace_geometry import angles_towards, hanging_angles  # noqa: E402
from lacectl.sim.scene import MAX_TIMESTEP, REACH, backend_settings, choice, number  # noqa: E402
from lacectl.sim import palette  # noqa: E402
from lacectl.sim.system import DEFAULT_CAMERA, SIDES, ShoeSystem, SystemInfo  # noqa: E402

LACE_COLORS = (palette.LACE["left"], palette.LACE["right"])      # the one palette (lacectl/sim/palette.py)


@dataclass(frozen=True)
class PyBulletSettings:
    """The settings a scene's `backend: {pybullet: {...}}` may give: the step and the solver iterations (None: the
    scene's sim.timestep and sim.solver_iterations, 1 ms and 50), then setPhysicsEngineParameter's by Bullet's
    names, where None is Bullet's own, not passed. lacectl fixes numSubSteps 0 and deterministicOverlappingPairs 1.
    1.25 ms with 20 iterations and 3 non-contact passes runs 1.18x faster and keeps all 200 benchmark full-tie
    verdicts, but fails the nominal first throw and loses lifts of policies that press hard, so it is not the
    default (docs/results.md, "Why PyBullet stays under 3.5x")."""
    timestep: float | None = number(None, 0, MAX_TIMESTEP, lo_open=True, doc="s; None: the scene's sim.timestep")
    numSolverIterations: int | None = number(None, 1, 10000, doc="per step; None: the scene's "
                                             "sim.solver_iterations. The step's cost grows with it")
    contactBreakingThreshold: float = number(0.005, 0, REACH, lo_open=True, doc="m; Bullet's default 2 cm keeps "
                                             "many speculative contacts around 1 cm laces, 5 mm gave the same stage-1 "
                                             "outcome on 24 benchmark conditions, about 25% faster")
    erp: float | None = number(None, 0, 1.0, doc="joint error reduction per step")
    contactERP: float | None = number(None, 0, 1.0, doc="contact error reduction per step")
    frictionERP: float | None = number(None, 0, 1.0)
    enableConeFriction: int | None = choice(None, (0, 1), doc="1: one implicit friction cone, 0: a pyramid")
    numNonContactInnerIterations: int | None = number(None, 1, 10000, doc="passes over the joint limits and "
                                                      "motors in each solver iteration (Bullet's own: 1)")
    constraintSolverType: int | None = choice(None, (1, 2, 3), doc="1 SI, 2 MLCP-PGS, 3 MLCP-Dantzig")
    solverResidualThreshold: float | None = number(None, 0, 1.0, doc="the solver stops once its squared residual "
                                                   "is below it")
    contactSlop: float | None = number(None, 0, REACH, doc="m")
    useSplitImpulse: int | None = choice(None, (0, 1))
    splitImpulsePenetrationThreshold: float | None = number(None, -REACH, REACH, doc="m")
    restitutionVelocityThreshold: float | None = number(None, 0, 1000.0, doc="m/s")
    allowedCcdPenetration: float | None = number(None, 0, REACH, doc="m")
    globalCFM: float | None = number(None, 0, 1.0)
    warmStartingFactor: float | None = number(None, 0, 1.0)
    enableSAT: int | None = choice(None, (0, 1))
    minimumSolverIslandSize: int | None = number(None, 1, 1_000_000)

    def parameters(self) -> dict:
        """The keywords for setPhysicsEngineParameter: each setting that is not None, whole numbers as int
        (Bullet refuses 3.0 for an integer), the step as Bullet's fixedTimeStep."""
        hints = typing.get_type_hints(PyBulletSettings)
        out = {k: int(v) if int in typing.get_args(hints[k]) else v
               for k, v in dataclasses.asdict(self).items() if v is not None}
        if "timestep" in out:
            out["fixedTimeStep"] = out.pop("timestep")
        return out


def engine_settings(scene) -> PyBulletSettings:
    """The scene's PyBullet settings (lacectl.sim.scene.backend_settings), the step and the iterations resolved
    (None: the scene's sim.timestep and sim.solver_iterations)."""
    return backend_settings(scene, "pybullet", PyBulletSettings, timestep=scene.sim.timestep,
                            numSolverIterations=scene.sim.solver_iterations)


MAX_LINKS_PER_LACE = 64   # a lace is one multibody of 2 (n - 1) links; Bullet keeps the first 127 of more, silently


def _quiet_client() -> BulletClient:
    """A DIRECT client, without the 'argv[0]=' line Bullet's C code prints on connect."""
    with _silenced(1):
        return BulletClient(connection_mode=pb.DIRECT)


def _rot_x(a):
    return pb.getQuaternionFromEuler([a, 0.0, 0.0])


class _Gripper:
    """One floating gripper: body (base) and two prismatic fingers (links 0, 1)."""

    def __init__(self, system, position, rpy, color):
        c, g = system.client, system.scene.gripper
        bx, by, bz = (0.5 * v for v in g.body_size)
        fx, fy, fz = (0.5 * v for v in g.finger_size)
        kx, ky, kz = (0.5 * v for v in g.block_size)
        body_col = c.createCollisionShape(pb.GEOM_BOX, halfExtents=[bx, by, bz])
        body_vis = c.createVisualShape(pb.GEOM_BOX, halfExtents=[bx, by, bz], rgbaColor=color)
        cols, viss = [], []
        for sign in (-1.0, 1.0):
            # finger link frame on the finger's inner face; x points outwards
            centers = [[sign * fx, by + fy, 0.0],
                       [sign * (kx - g.block_inset), by + 2 * fy - ky, 0.0]]
            ext = [[fx, fy, fz], [kx, ky, kz]]
            cols.append(c.createCollisionShapeArray([pb.GEOM_BOX] * 2, halfExtents=ext,
                                                    collisionFramePositions=centers))
            viss.append(c.createVisualShapeArray([pb.GEOM_BOX] * 2, halfExtents=ext,
                                                 visualFramePositions=centers,
                                                 rgbaColors=[palette.FINGER] * 2))
        self.body = c.createMultiBody(
            baseMass=g.body_mass, baseCollisionShapeIndex=body_col, baseVisualShapeIndex=body_vis,
            basePosition=list(position), baseOrientation=pb.getQuaternionFromEuler(list(rpy)),
            linkMasses=[g.finger_mass] * 2, linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss, linkPositions=[[0, 0, 0]] * 2,
            linkOrientations=[[0, 0, 0, 1]] * 2, linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2, linkParentIndices=[0, 0],
            linkJointTypes=[pb.JOINT_PRISMATIC] * 2, linkJointAxis=[[-1, 0, 0], [1, 0, 0]])
        for j in (-1, 0, 1):
            c.changeDynamics(self.body, j, lateralFriction=g.friction, linearDamping=0.0,
                             angularDamping=0.0)
        for j in (0, 1):
            c.changeDynamics(self.body, j, jointLowerLimit=0.0, jointUpperLimit=0.5 * g.max_width)
        self.quat = pb.getQuaternionFromEuler(list(rpy))
        self.start = (list(position), g.start_width)
        weight = -system.scene.sim.gravity * (g.body_mass + 2 * g.finger_mass)
        self.pid = SpatialPID(system.scene.controller, system.dt, weight)


# the arms' joint servos (scene.robot.kind: iiwa): Bullet's position motor, a velocity constraint each step whose
# target corrects this fraction of the position error (positionGain) plus the commanded rate, under the joint's
# torque limit (KUKA's, lacectl/data/robots/iiwa14.yaml)
ARM_POSITION_GAIN = 0.05
ARM_VELOCITY_GAIN = 1.0
PEDESTAL_HALF_WIDTH = 0.1    # m: the square column each arm's base stands on, from the floor


class _Arm:
    """One arm: the robot's URDF, fixed at its base on a pedestal, the gripper welded at its flange."""

    def __init__(self, system, side: int, gripper: _Gripper):
        c, model = system.client, system.arms.arm
        base = model.bases[("left", "right")[side]]
        quat = pb.getQuaternionFromEuler([0.0, 0.0, math.atan2(base[1, 0], base[0, 0])])
        h = 0.5 * base[2, 3]
        if h > 0:
            self.pedestal = c.createMultiBody(
                0, c.createCollisionShape(pb.GEOM_BOX, halfExtents=[PEDESTAL_HALF_WIDTH] * 2 + [h]),
                c.createVisualShape(pb.GEOM_BOX, halfExtents=[PEDESTAL_HALF_WIDTH] * 2 + [h],
                                    rgbaColor=palette.CONNECTOR),
                basePosition=[base[0, 3], base[1, 3], h])
        with _silenced(1), _silenced(2):
            self.body = c.loadURDF(str(model.urdf), basePosition=base[:3, 3].tolist(), baseOrientation=quat,
                                   useFixedBase=True)
        self.joints = list(range(model.dof))
        self.flange = model.dof - 1         # the URDF's last link (joint 7's)
        self.torques = model.max_torque.tolist()
        if h > 0:
            c.setCollisionFilterPair(self.pedestal, self.body, -1, -1, 0)
        c.setJointMotorControlArray(self.body, self.joints, pb.VELOCITY_CONTROL, forces=[0.0] * model.dof)
        # the gripper welded at the flange: Bullet's constraint frame is in the link's centre-of-mass frame
        com_pos, com_orn = c.getDynamicsInfo(self.body, self.flange)[3:5]
        F = model.flange_to_gripper()
        inv_pos, inv_orn = pb.invertTransform(com_pos, com_orn)
        pos, orn = pb.multiplyTransforms(inv_pos, inv_orn, F[:3, 3].tolist(), _quaternion(F[:3, :3]))
        self.weld = c.createConstraint(self.body, self.flange, gripper.body, -1, pb.JOINT_FIXED, [0, 0, 0],
                                       parentFramePosition=pos, childFramePosition=[0, 0, 0],
                                       parentFrameOrientation=orn)
        c.changeConstraint(self.weld, maxForce=1e5)
        for link in (-1, 0, 1):
            for arm_link in (self.flange, self.flange - 1):
                c.setCollisionFilterPair(self.body, gripper.body, arm_link, link, 0)


def _quaternion(R) -> list:
    """A rotation matrix's quaternion (x, y, z, w), as PyBullet takes it."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return [x, y, z, w]


class PyBulletShoeSystem(ShoeSystem):
    """ShoeSystem on PyBullet. `scene.backend['pybullet']` may override PyBulletSettings' defaults. With arms
    (scene.robot.kind: iiwa) each gripper is welded to an arm's flange and the arms' joint servos track the
    differential IK's commands (lacectl.sim.arm_drive)."""
    max_links_per_lace = MAX_LINKS_PER_LACE
    max_links_why = f"PyBullet's multibody holds at most {MAX_LINKS_PER_LACE}"
    robots = ("floating", "iiwa")

    def __init__(self, scene):
        self.engine = engine_settings(scene)
        super().__init__(scene, self.engine.timestep, "scene.backend.pybullet.timestep")
        self.client = None
        try:
            self._new_world()
            self._check_explicit_damping()
        except ConfigError:
            self.close()
            raise
        self.reset()

    def _new_world(self):
        """A new client with the scene built in it and its start saved, the old client closed."""
        self.close()
        self.client = _quiet_client()
        self._build(self.engine.parameters())
        self._world_state = self.client.saveState()
        self._has_run = False

    # --- building ----------------------------------------------------------------
    def _build(self, extras):
        c, s = self.client, self.scene
        c.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1, **extras)
        c.setGravity(0, 0, s.sim.gravity)
        sh = s.shoe
        q_shoe = pb.getQuaternionFromEuler([0, math.pi / 2, 0])  # cylinder axis along world x
        self.shoe = c.createMultiBody(
            0, c.createCollisionShape(pb.GEOM_CYLINDER, radius=sh.radius, height=sh.length),
            c.createVisualShape(pb.GEOM_CYLINDER, radius=sh.radius, length=sh.length,
                                rgbaColor=palette.SHOE),
            basePosition=list(sh.center), baseOrientation=q_shoe)
        c.changeDynamics(self.shoe, -1, lateralFriction=sh.friction)
        la, co = s.lace, s.connector
        self.connector = c.createMultiBody(
            0, c.createCollisionShape(pb.GEOM_CYLINDER, radius=co.radius, height=2 * la.anchor_y),
            c.createVisualShape(pb.GEOM_CYLINDER, radius=co.radius, length=2 * la.anchor_y,
                                rgbaColor=palette.CONNECTOR),
            basePosition=[0, 0, la.anchor_z], baseOrientation=_rot_x(math.pi / 2))
        c.changeDynamics(self.connector, -1, lateralFriction=co.friction)
        self.laces = [self._build_lace(side, color) for side, color in zip(SIDES, LACE_COLORS)]
        g = s.gripper
        self.grippers = [_Gripper(self, g.left_position, g.left_rpy, palette.GRIPPER["left"]),
                         _Gripper(self, g.right_position, g.right_rpy, palette.GRIPPER["right"])]
        self.arm_bodies = [] if self.arms is None else [_Arm(self, s, gr) for s, gr in enumerate(self.grippers)]
        n = len(la.link_lengths)
        self._real_links = [-1] + [2 * i - 1 for i in range(1, n)]
        self._lace_joints = list(range(2 * (n - 1)))
        # per lace joint (two at the start of each link after the anchor), the length of lace beyond it: a point
        # on the lace moves at most sum over joints of |qdot| x that length, the anchor being still
        L = self.scene.lace.link_lengths
        self._reach = np.repeat([sum(L[i:]) for i in range(1, n)], 2)
        self._bodies = {"grippers": [gr.body for gr in self.grippers], "laces": self.laces}

    def _check_explicit_damping(self):
        c, body = self.client, self.grippers[0].body
        infos = [c.getDynamicsInfo(body, j) for j in (-1, 0, 1)]
        check_explicit_damping(self.scene.controller, self.dt, sum(i[0] for i in infos),
                               min(sum(i[2][k] for i in infos) for k in range(3)), "PyBullet",
                               "backend.pybullet.timestep")

    def _build_lace(self, side, color):
        c, la = self.client, self.scene.lace
        L, r = la.link_lengths, la.radius
        def shapes(length):
            col = c.createCollisionShape(pb.GEOM_CAPSULE, radius=r, height=length,
                                         collisionFramePosition=[0, 0, 0.5 * length])
            vis = c.createVisualShape(pb.GEOM_CAPSULE, radius=r, length=length,
                                      visualFramePosition=[0, 0, 0.5 * length], rgbaColor=color)
            return col, vis
        masses, cols, viss, pos, parents, axes, inertial = ([] for _ in range(7))
        for i in range(1, len(L)):
            col, vis = shapes(L[i])
            # a dummy link, the first revolute (about local x): no shape, tiny mass; then the link itself, the
            # second revolute (about local y)
            for link in ((1e-4, -1, -1, [0, 0, L[i - 1]], 0 if i == 1 else 2 * i - 2, [1, 0, 0], [0, 0, 0]),
                         (la.link_mass, col, vis, [0, 0, 0], 2 * i - 1, [0, 1, 0], [0, 0, 0.5 * L[i]])):
                for values, v in zip((masses, cols, viss, pos, parents, axes, inertial), link):
                    values.append(v)
        types = [pb.JOINT_REVOLUTE] * len(masses)
        col0, vis0 = shapes(L[0])
        m = len(masses)
        body = c.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=col0, baseVisualShapeIndex=vis0,
            basePosition=[0, side * la.anchor_y, la.anchor_z], baseOrientation=_rot_x(-side * math.pi / 2),
            linkMasses=masses, linkCollisionShapeIndices=cols, linkVisualShapeIndices=viss,
            linkPositions=pos, linkOrientations=[[0, 0, 0, 1]] * m,
            linkInertialFramePositions=inertial, linkInertialFrameOrientations=[[0, 0, 0, 1]] * m,
            linkParentIndices=parents, linkJointTypes=types, linkJointAxis=axes,
            flags=pb.URDF_USE_SELF_COLLISION)
        real = [-1] + [2 * i - 1 for i in range(1, len(L))]
        for a, b in zip(real[:-1], real[1:]):
            c.setCollisionFilterPair(body, body, a, b, 0)
        c.setJointMotorControlArray(body, list(range(m)), pb.VELOCITY_CONTROL, forces=[0.0] * m)
        for j in range(-1, m):
            c.changeDynamics(body, j, lateralFriction=la.friction, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=la.joint_damping)
        for j in range(m) if la.joint_limit < math.pi else ():
            c.changeDynamics(body, j, jointLowerLimit=-la.joint_limit, jointUpperLimit=la.joint_limit)
        return body

    # --- ShoeSystem ----------------------------------------------------------------
    @property
    def info(self) -> SystemInfo:
        return SystemInfo("pybullet", pb.getAPIVersion().__str__(), self.dt, extras=self.engine.parameters())

    # --- engine hooks --------------------------------------------------------------
    def restore_world(self):
        """The built world, in a new client (28 ms) if this one has run: the client keeps history
        that restoreState leaves alone, and full demonstrations on a restored world could end differently
        from a fresh system's (docs/results.md, "Reset determinism")."""
        if self._has_run:
            self._new_world()
        self.client.restoreState(self._world_state)

    def place_lace(self, arm, offsets, rest):
        c, la, side = self.client, self.scene.lace, SIDES[arm]
        body = self.laces[arm]
        anchor = np.array([0.0, side * la.anchor_y, la.anchor_z]) + offsets[:3]
        q_anchor = pb.multiplyTransforms([0, 0, 0], pb.getQuaternionFromEuler(offsets[3:].tolist()),
                                         [0, 0, 0], _rot_x(-side * math.pi / 2))[1]
        c.resetBasePositionAndOrientation(body, anchor.tolist(), q_anchor)
        R = np.array(pb.getMatrixFromQuaternion(q_anchor)).reshape(3, 3)
        q = (hanging_angles(R, len(la.link_lengths)) if rest is None
             else angles_towards(R, rest.directions, rest.bounds))
        for j, a in enumerate(q):
            c.resetJointState(body, j, float(a), 0.0)

    def lace_joint_positions(self, arm):
        return np.array([s[0] for s in self.client.getJointStates(self.laces[arm], self._lace_joints)])

    def scale_lace_velocities(self, factor):
        c, joints = self.client, self._lace_joints
        for body in self.laces:       # one call per lace: it runs every update of every settle
            states = c.getJointStates(body, joints)
            c.resetJointStatesMultiDof(body, joints, targetValues=[[s[0]] for s in states],
                                       targetVelocities=[[factor * s[1]] for s in states])

    def place_grippers(self):
        c = self.client
        if self.arms is not None:
            self.arms.reset()
            poses = self.arms.gripper_poses()
        for s, gr in enumerate(self.grippers):
            pos, w = gr.start
            quat = gr.quat
            if self.arms is not None:       # the arm at its start, the gripper where its flange holds it
                arm = self.arm_bodies[s]
                for j, q in zip(arm.joints, self.arms.start[s]):
                    c.resetJointState(arm.body, j, float(q), 0.0)
                pos, quat = poses[s, :3, 3].tolist(), _quaternion(poses[s, :3, :3])
            c.resetBasePositionAndOrientation(gr.body, pos, quat)
            c.resetBaseVelocity(gr.body, [0, 0, 0], [0, 0, 0])
            for j in (0, 1):
                c.resetJointState(gr.body, j, 0.5 * w, 0.0)
            gr.pid.reset()
        if self.arms is not None:
            self._servo_arms(self.arms.start, np.zeros_like(self.arms.start))

    def begin_run(self):
        self._has_run = True

    def apply_setpoints(self):
        force = [self.scene.controller.finger_force_limit] * 2
        for gr, sp in zip(self.grippers, self.setpoints):
            half = 0.5 * sp.current[3]
            self.client.setJointMotorControlArray(gr.body, [0, 1], pb.POSITION_CONTROL,
                                                  targetPositions=[half, half], forces=force)
        if self.arms is not None:
            self._servo_arms(*self.arms.command(self.setpoints))

    def _servo_arms(self, q, qd):
        """Each arm's joint servos to commanded joints q (2, n) and rates qd (2, n)."""
        n = len(q[0])
        for s, arm in enumerate(self.arm_bodies):
            self.client.setJointMotorControlArray(
                arm.body, arm.joints, pb.POSITION_CONTROL, targetPositions=q[s].tolist(),
                targetVelocities=qd[s].tolist(), forces=arm.torques, positionGains=[ARM_POSITION_GAIN] * n,
                velocityGains=[ARM_VELOCITY_GAIN] * n)

    def advance(self, steps):
        """The PID's forces every physics step. The per-step calls go to pybullet directly:
        BulletClient's per-call attribute lookup was a tenth of the Python time."""
        cid, step_simulation = self.client._client, pb.stepSimulation
        if self.arms is not None:       # the joint servos are Bullet's own, the gripper PID is not used
            for _ in range(steps):
                step_simulation(physicsClientId=cid)
                self._time += self.dt
            return
        get_pose, get_velocity = pb.getBasePositionAndOrientation, pb.getBaseVelocity
        apply_force, apply_torque = pb.applyExternalForce, pb.applyExternalTorque
        arms = list(zip(self.grippers, self.setpoints))
        for _ in range(steps):
            for gr, sp in arms:
                pos, quat = get_pose(gr.body, physicsClientId=cid)
                vel, omega = get_velocity(gr.body, physicsClientId=cid)
                force, torque = gr.pid(pos, quat, vel, omega, sp.current[:3], gr.quat)
                apply_force(gr.body, -1, force, pos, pb.WORLD_FRAME, physicsClientId=cid)
                apply_torque(gr.body, -1, torque, pb.WORLD_FRAME, physicsClientId=cid)
            step_simulation(physicsClientId=cid)
            self._time += self.dt

    def gripper_speeds_squared(self):
        vels = [self.client.getBaseVelocity(gr.body)[0] for gr in self.grippers]
        return [v[0] * v[0] + v[1] * v[1] + v[2] * v[2] for v in vels]

    def divergence(self) -> str:
        c = self.client
        vmax = self.scene.sim.max_speed
        for name, b in (("left gripper", self.grippers[0].body), ("right gripper", self.grippers[1].body)):
            v = np.asarray(c.getBaseVelocity(b)[0])
            if not np.all(np.isfinite(v)) or np.linalg.norm(v) > vmax:
                return f"{name} diverged: speed {np.linalg.norm(v):.3g} m/s"
        for name, b in zip(("left lace", "right lace"), self.laces):
            states = c.getLinkStates(b, self._real_links[1:], computeLinkVelocity=1)
            v = np.array([s[6] for s in states])
            speed = np.linalg.norm(v, axis=1).max()
            if not np.isfinite(speed) or speed > vmax:
                return f"{name} diverged: link speed {speed:.3g} m/s"
        return "" if self._laces_clearly_sound() else self.lace_defect()

    def divergence_screen(self, interval):
        """Every update, from the joint states and the grippers' speeds alone (a seventh of divergence()'s cost):
        '' where divergence() surely finds nothing, else divergence(). Sure: each gripper under sim.max_speed,
        every lace point under half of it by the bound sum |qdot| x the lace beyond each joint (half: Bullet's
        link velocities may lag the joint rates by a step), and the joint positions clearly sound."""
        c, vmax = self.client, self.scene.sim.max_speed
        for gr in self.grippers:
            v = c.getBaseVelocity(gr.body)[0]
            if not v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < vmax * vmax:     # NaN fails it too
                return self.divergence()
        bound, dt = self._clearly_sound_bound(), self.dt
        for body in self.laces:
            states = np.array([s[:2] for s in c.getJointStates(body, self._lace_joints)])
            q, qdot = np.abs(states[:, 0]), np.abs(states[:, 1])
            if not (qdot @ self._reach < 0.5 * vmax and (q + qdot * dt < bound).all()):
                return self.divergence()
        return ""

    def _clearly_sound_bound(self) -> float:
        """|q| + |qdot| dt under this for every lace joint: the frames surely within lace_defect's break angle."""
        la = self.scene.lace
        return la.joint_limit + self.scene.sim.max_joint_excess - 0.01 if la.joint_limit < math.pi else math.inf

    def _laces_clearly_sound(self) -> bool:
        """True if lace_defect would find nothing, judged from the joint positions alone (a third of
        its cost; it runs every control update). Bullet's link frames lag the joint positions q by one
        step, at q - qdot dt (to 1e-6 rad over a full demonstration), and a Featherstone chain cannot
        tear: with every |q| + |qdot| dt finite and 0.01 rad inside the break angle, so are the frames."""
        bound, dt = self._clearly_sound_bound(), self.dt
        for body in self.laces:
            for q, qdot, *_ in self.client.getJointStates(body, self._lace_joints):
                if not abs(q) + abs(qdot) * dt < bound:      # NaN fails it too
                    return False
        return True

    def lace_links(self, lace):
        c = self.client
        body = self.laces[0 if lace == "left" else 1]
        base = c.getBasePositionAndOrientation(body)
        states = c.getLinkStates(body, self._real_links[1:])
        pos = [base[0]] + [s[4] for s in states]
        quats = [base[1]] + [s[5] for s in states]
        rots = np.array([c.getMatrixFromQuaternion(q) for q in quats]).reshape(-1, 3, 3)
        return np.array(pos), rots

    def gripper_state(self):
        c = self.client
        pos, rot, widths = [], [], []
        for gr in self.grippers:
            p, q = c.getBasePositionAndOrientation(gr.body)
            pos.append(p)
            rot.append(np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3))
            js = c.getJointStates(gr.body, [0, 1])
            widths.append(js[0][0] + js[1][0])
        targets = [sp.goal for sp in self.setpoints]
        return np.array(pos), np.array(rot), np.array(widths), np.array(targets)

    def contacts(self) -> int:
        return len(self.client.getContactPoints())

    def gripper_lace_contacts(self):
        c = self.client
        return np.array([[len(c.getContactPoints(gr.body, lace)) > 0 for lace in self.laces]
                         for gr in self.grippers])

    def gripper_lace_forces(self):
        c = self.client
        return np.array([[sum(p[9] for p in c.getContactPoints(gr.body, lace)) for lace in self.laces]
                         for gr in self.grippers])

    def penetration(self) -> float:
        return max([0.0] + [-p[8] for p in self.client.getContactPoints()])   # p[8]: signed distance

    def save_state(self):
        """A branch point, until the next reset (which may start a new client). Every restore of it
        gives bitwise the same continuation; the run that simply goes on from here can differ by
        ~1e-4 m, as Bullet's contact cache (solver warm starts) is not part of the saved state."""
        return (self.client, self.client.saveState(), self._time,
                [(sp.state(), list(gr.pid.integral)) for gr, sp in zip(self.grippers, self.setpoints)],
                None if self.arms is None else self.arms.state())

    def restore_state(self, state) -> None:
        client, sid, t, ctrl, arms = state
        if client is not self.client:
            raise ValueError("state: saved before the last reset(); a branch point lasts until the next reset")
        self.client.restoreState(sid)
        self._has_run = True
        self._time = t
        for gr, sp, (sp_state, integral) in zip(self.grippers, self.setpoints, ctrl):
            sp.set_state(sp_state)
            gr.pid.integral = list(integral)
        if arms is not None:
            self.arms.restore(arms)
            # the servos' targets are the motors' settings, not part of Bullet's saved state: commanded again
            self._servo_arms(self.arms.q, self.arms.ik.qd.reshape(2, -1))

    def render(self, width=640, height=480, camera=None) -> np.ndarray:
        cam = {**DEFAULT_CAMERA, **(camera or {})}
        view = self.client.computeViewMatrixFromYawPitchRoll(cam["target"], cam["distance"], cam["yaw"],
                                                             cam["pitch"], 0.0, 2)
        proj = self.client.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0)
        img = self.client.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER,
                                         lightDirection=[1.0, 0.5, 2.0], shadow=0)
        return np.asarray(img[2], dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def close(self) -> None:
        if self.client is not None:
            try:
                self.client.disconnect()
            except pb.error:
                pass
            self.client = None
