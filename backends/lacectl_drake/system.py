"""The shoe scene in Drake, the thesis's own engine, built from the same SceneConfig as every backend.

A discrete MultibodyPlant (point contact, the SAP solver with its lagged friction
approximation: SAP's own lets a hooked lace glide off a finger) with a SceneGraph.
Laces are chains of capsules, two revolute joints between neighbours (about the
parent's x, through a massless body, then y), with limits and damping; the
collision between neighbouring links is filtered, every other pair collides.
Each lace's anchor link is a floating body whose joint is locked (SAP's joint
locking), so an initial condition moves it without rebuilding the plant.
Grippers are floating bodies driven as the original drove them: lacectl's
setpoint generator and spatial-force PID, applied every physics step as an
externally applied spatial force; the fingers are prismatic joints under SAP's
implicit PD control (kp 4000, kd 5, 40 N). With arms (scene.robot.kind: iiwa) each gripper is welded to an
iiwa's flange instead: the arm is the URDF lacectl.sim.arm reads (pybullet_data's kuka_iiwa, its collision
meshes read as the convex hulls of their .obj twins, since Drake reads no STL), its joints under SAP's implicit PD
(the joint servos of the other engines) fed the differential IK's commands every control update, its weight
off (gravity disabled on the arms: the robot's own gravity compensation).

The plant is built once; reset() (the control flow is ShoeSystem's) copies the
built context back, which is exact. Engine settings live in the scene's
`backend: {drake: {...}}` (docs/scene-model.md), read as DrakeSettings.
"""
from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import re
from dataclasses import dataclass
from importlib.metadata import version

import numpy as np
from pydrake.geometry import (Box, Capsule, ClippingRange, CollisionFilterDeclaration, ColorRenderCamera,
                              Cylinder, GeometrySet, MakeRenderEngineVtk, RenderCameraCore,
                              RenderEngineVtkParams)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction, ExternallyAppliedSpatialForce,
                                     MultibodyPlantConfig)
from pydrake.multibody.tree import (FixedOffsetFrame, PdControllerGains, PrismaticJoint, QuaternionFloatingJoint,
                                    RevoluteJoint, SpatialInertia)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo

from lacectl.sim.gripper_control import SpatialPID, check_explicit_damping
from lacectl.sim.lace_geometry import angles_towards, hanging_angles
from lacectl.sim.scene import MAX_GAIN, MAX_TIMESTEP, REACH, backend_settings, choice, number
from lacectl.sim import palette
from lacectl.sim.arm_drive import ROTOR_INERTIA, SERVO_KP, SERVO_KV
from lacectl.sim.system import DEFAULT_CAMERA, SIDES, ShoeSystem, SystemInfo

NAMES = ("left", "right")
LACE_RGBA = tuple(palette.LACE[n] for n in NAMES)          # the one palette (lacectl/sim/palette.py)
GRIPPER_RGBA = tuple(palette.GRIPPER[n] for n in NAMES)
APPROXIMATIONS = ("sap", "tamsi", "similar", "lagged")


@dataclass(frozen=True)
class DrakeSettings:
    """Drake's engine settings, the scene's `backend: {drake: {...}}` (docs/scene-model.md); each one not given
    keeps its default here."""
    timestep: float | None = number(None, 0, MAX_TIMESTEP, lo_open=True,
                                    doc="s; None: the scene's sim.timestep (1 ms; 2.5 ms diverges in the lift)")
    discrete_contact_approximation: str = choice("lagged", APPROXIMATIONS, doc="the SAP solver; 'sap' glides "
                                                 "(module docstring), 'tamsi' is the thesis's era")
    penetration_allowance: float = number(0.001, 0, REACH, lo_open=True,
                                          doc="m: sets the point-contact stiffness (the original's config)")
    stiction_tolerance: float = number(0.001, 0, 1000.0, lo_open=True, doc="m/s (thesis Table 2.1)")
    sap_near_rigid_threshold: float = number(1.0, 0, 1000.0, doc="SAP's regularization of near-rigid contacts "
                                             "(Drake's default; 0 turns it off)")
    finger_kp: float = number(4000.0, 0, MAX_GAIN, lo_open=True, doc="N/m, the original's finger PD")
    finger_kd: float = number(5.0, 0, MAX_GAIN, lo_open=True, doc="N s/m")


def engine_settings(scene) -> DrakeSettings:
    """The scene's Drake settings (lacectl.sim.scene.backend_settings), the timestep resolved."""
    return backend_settings(scene, "drake", DrakeSettings, timestep=scene.sim.timestep)


def _anchor_rotation(side) -> RotationMatrix:
    """The anchor link's frame: z runs outwards along y (-y for the left lace)."""
    return RotationMatrix.MakeXRotation(-side * math.pi / 2)


def _rpy(rpy) -> RotationMatrix:
    """PyBullet's and ROS's convention: R = Rz(yaw) Ry(pitch) Rx(roll), as Drake's RollPitchYaw."""
    return RotationMatrix(RollPitchYaw(*[float(v) for v in rpy]))


def _box_inertia(mass, half, center) -> SpatialInertia:
    """A solid box of `mass` and half extents `half`, centred at `center` in the body frame, about the origin."""
    return SpatialInertia.SolidBoxWithMass(mass, *(2 * h for h in half)).Shift(-np.asarray(center, dtype=float))


PEDESTAL_HALF_WIDTH = 0.1   # m: the square column each arm's base stands on (the arms' joint servos are SAP's
#                             implicit PD with lacectl.sim.arm_drive's gains and rotor inertia, under KUKA's torques)


def _drake_urdf(urdf) -> str:
    """The arm's URDF as Drake reads it: mesh paths absolute, each .stl (collision) its .obj twin."""
    text = urdf.read_text()
    return re.sub(r'filename="([^"/][^"]*?)(\.stl|\.obj)"',
                  lambda m: f'filename="{(urdf.parent / m.group(1)).as_uri()}.obj"', text)


class DrakeShoeSystem(ShoeSystem):
    """ShoeSystem on Drake. `scene.backend['drake']` may override DrakeSettings' defaults."""
    robots = ("floating", "iiwa")
    max_links_per_lace = None   # no engine limit; the scene's 128 bounds the work (Drake's step cost grows fastest)

    def __init__(self, scene):
        self.engine = engine_settings(scene)
        super().__init__(scene, self.engine.timestep, "scene.backend.drake.timestep")
        self._build()
        pc, bodies = self.plant_context, [self._grippers[0], *self._fingers[0]]
        mass = sum(b.CalcSpatialInertiaInBodyFrame(pc).get_mass() for b in bodies)
        # the fingers' frames sit on the body's origin (a few mm along x), unrotated: their moments add
        inertia = sum(b.CalcSpatialInertiaInBodyFrame(pc).CalcRotationalInertia().CopyToFullMatrix3() for b in bodies)
        check_explicit_damping(scene.controller, self.dt, mass, float(np.diag(inertia).min()), "Drake",
                               "backend.drake.timestep")
        self._failure = ""
        self._time = 0.0
        self.reset()

    # --- building ----------------------------------------------------------------
    def _build(self):
        s, e = self.scene, self.engine
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(
            time_step=self.dt, discrete_contact_approximation=e.discrete_contact_approximation,
            penetration_allowance=e.penetration_allowance, stiction_tolerance=e.stiction_tolerance,
            sap_near_rigid_threshold=e.sap_near_rigid_threshold, contact_model="point")
        plant, sg = AddMultibodyPlant(config, builder)
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, s.sim.gravity])
        self.plant, self.scene_graph = plant, sg
        world = plant.world_body()
        sh, la, co, g = s.shoe, s.lace, s.connector, s.gripper
        # the shoe and connector on a body welded to the world, not on the world body: with a joint locked,
        # Drake 1.51's contact filter indexes the world body's (invalid) tree and crashes on any contact with it
        shoe_body = plant.AddRigidBody("shoe", SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
        plant.WeldFrames(world.body_frame(), shoe_body.body_frame())
        static = [_geometry(plant, shoe_body, RigidTransform(RotationMatrix.MakeYRotation(math.pi / 2),
                                                             list(sh.center)),
                            Cylinder(sh.radius, sh.length), "shoe", sh.friction, palette.SHOE),
                  _geometry(plant, shoe_body, RigidTransform(RotationMatrix.MakeXRotation(math.pi / 2),
                                                             [0, 0, la.anchor_z]),
                            Cylinder(co.radius, 2 * la.anchor_y), "connector", co.friction, palette.CONNECTOR)]
        self._add_laces(plant, world)
        self._add_grippers(plant, world)
        static += self._add_arms(plant, world, shoe_body)
        plant.Finalize()
        # neighbouring lace links do not collide (they are two joints apart), nor the static parts with the
        # anchors (locked, so static too), nor a gripper's fingers with each other
        manager = sg.collision_filter_manager()
        anchors = [geoms[0] for geoms in self._lace_geoms]
        manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(static + anchors)))
        for geoms in self._lace_geoms:
            for a, b in zip(geoms[:-1], geoms[1:]):
                manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet([a, b])))
        for geoms in self._gripper_geoms:
            manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(geoms[1:])))
        # within an arm no pair collides, nor its last two links with its gripper, nor its base with the pedestals
        for side, bodies in enumerate(self._arm_bodies):
            arm = plant.CollectRegisteredGeometries(bodies)
            manager.Apply(CollisionFilterDeclaration().ExcludeWithin(arm))
            manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
                plant.CollectRegisteredGeometries(bodies[-2:]), GeometrySet(self._gripper_geoms[side])))
            manager.Apply(CollisionFilterDeclaration().ExcludeBetween(
                plant.CollectRegisteredGeometries(bodies[:2]), GeometrySet(static)))
        try:        # offscreen through EGL; a machine without it still simulates, and render() says why not
            with _quiet_drake():        # the arms' meshes carry materials of their own beside the URDF's: not news
                sg.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams(backend="EGL",
                                                                                default_clear_color=[1.0, 1.0, 1.0])))
            self._render_error = ""
        except RuntimeError as exc:
            self._render_error = str(exc).splitlines()[0]
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = sg.GetMyMutableContextFromRoot(self.context)
        for j in self._anchor_joints:
            j.Lock(self.plant_context)
        self._force_port = plant.get_applied_spatial_force_input_port()
        for inst in self._instances:
            plant.get_actuation_input_port(inst).FixValue(self.plant_context, np.zeros(2))
        self._desired_ports = [plant.get_desired_state_input_port(inst) for inst in self._instances]
        self._arm_ports = []
        for inst in self._arm_instances:
            plant.get_actuation_input_port(inst).FixValue(self.plant_context, np.zeros(self.arms.arm.dof))
            self._arm_ports.append(plant.get_desired_state_input_port(inst))
        if self.arms is not None:
            self._force_port.FixValue(self.plant_context, [])
        self._built = self.context.Clone()
        # bodies -> owner: 1 + gripper side, 3 + lace side (for the contact pairs)
        self._owner = {}
        for side in (0, 1):
            for b in [self._grippers[side], *self._fingers[side]]:
                self._owner[b.index()] = 1 + side
            for b in self._lace_bodies[side]:
                self._owner[b.index()] = 3 + side
        weight = -s.sim.gravity * (g.body_mass + 2 * g.finger_mass)
        self._pids = [SpatialPID(s.controller, self.dt, weight) for _ in NAMES]
        self._grip_quat = [_xyzw(_rpy(rpy)) for rpy in (g.left_rpy, g.right_rpy)]
        self._grip_R = [_rpy(rpy) for rpy in (g.left_rpy, g.right_rpy)]
        self._lace_q_index = [np.array([j.position_start() for j in js]) for js in self._lace_joints]
        self._lace_v_index = [np.array([j.velocity_start() for j in js]) for js in self._lace_joints]
        self._grip_v_index = ([] if self.arms is not None else
                              [plant.GetJointByName(f"{n}_gripper").velocity_start() + 3 for n in NAMES])
        self._rate_limit = s.sim.max_speed / min(la.link_lengths)   # rad/s: a joint this fast moves a link past it

    def _add_laces(self, plant, world):
        """Per lace a chain of capsules, its anchor on a floating joint (locked once built)."""
        la = self.scene.lace
        L, r = la.link_lengths, la.radius
        limit = la.joint_limit if la.joint_limit < math.pi else math.inf
        self._lace_bodies, self._lace_joints, self._anchor_joints, self._lace_geoms = [], [], [], []
        for name, rgba in zip(NAMES, LACE_RGBA):
            inst = plant.AddModelInstance(f"{name}_lace")
            bodies, joints, geoms = [], [], []
            for i, length in enumerate(L):
                inertia = SpatialInertia.SolidCapsuleWithMass(la.link_mass, r, length, [0, 0, 1]).Shift(
                    [0, 0, -0.5 * length])
                body = plant.AddRigidBody(f"{name}_lace{i}", inst, inertia)
                geoms.append(_geometry(plant, body, RigidTransform([0, 0, 0.5 * length]), Capsule(r, length),
                                       f"{name}_lace{i}", la.friction, rgba))
                if i == 0:
                    self._anchor_joints.append(plant.AddJoint(QuaternionFloatingJoint(
                        f"{name}_anchor", world.body_frame(), body.body_frame())))
                else:
                    # the first revolute about the parent's x, through a massless body, then about its y
                    mid = plant.AddRigidBody(f"{name}_lace{i}_x", inst, SpatialInertia.Zero())
                    at = plant.AddFrame(_offset_frame(f"{name}_lace{i - 1}_end", bodies[-1], [0, 0, L[i - 1]]))
                    for axis, parent, child in (("x", at, mid.body_frame()),
                                                ("y", mid.body_frame(), body.body_frame())):
                        j = plant.AddJoint(RevoluteJoint(f"{name}_lace{i}_{axis}", parent, child,
                                                         [1.0, 0, 0] if axis == "x" else [0, 1.0, 0],
                                                         la.joint_damping))
                        j.set_position_limits([-limit], [limit])
                        joints.append(j)
                bodies.append(body)
            self._lace_bodies.append(bodies)
            self._lace_joints.append(joints)
            self._lace_geoms.append(geoms)

    def _add_grippers(self, plant, world):
        """Per gripper a floating body and two fingers on prismatic joints under SAP's implicit PD."""
        g, e = self.scene.gripper, self.engine
        self._grippers, self._fingers, self._finger_joints, self._gripper_geoms = [], [], [], []
        bx, by, bz = (0.5 * v for v in g.body_size)
        fx, fy, fz = (0.5 * v for v in g.finger_size)
        kx, ky, kz = (0.5 * v for v in g.block_size)
        vf, vb = fx * fy * fz, kx * ky * kz
        self._instances = []
        for name, rgba in zip(NAMES, GRIPPER_RGBA):
            inst = plant.AddModelInstance(f"{name}_gripper")
            self._instances.append(inst)
            body = plant.AddRigidBody(f"{name}_gripper", inst, _box_inertia(g.body_mass, (bx, by, bz), (0, 0, 0)))
            geoms = [_geometry(plant, body, RigidTransform(), Box(2 * bx, 2 * by, 2 * bz), f"{name}_gripper",
                               g.friction, rgba)]
            if self.arms is None:       # with arms, the flange holds it (_add_arms)
                plant.AddJoint(QuaternionFloatingJoint(f"{name}_gripper", world.body_frame(), body.body_frame()))
            fingers, fjoints = [], []
            for k, sign in enumerate((-1.0, 1.0)):
                centres = ([sign * fx, by + fy, 0.0], [sign * (kx - g.block_inset), by + 2 * fy - ky, 0.0])
                halves = ((fx, fy, fz), (kx, ky, kz))
                masses = (g.finger_mass * vf / (vf + vb), g.finger_mass * vb / (vf + vb))
                inertia = _box_inertia(masses[0], halves[0], centres[0])
                inertia += _box_inertia(masses[1], halves[1], centres[1])
                finger = plant.AddRigidBody(f"{name}_finger{k}", inst, inertia)
                for part, (c, h) in enumerate(zip(centres, halves)):
                    geoms.append(_geometry(plant, finger, RigidTransform(c), Box(*(2 * v for v in h)),
                                           f"{name}_finger{k}_{part}", g.friction, palette.FINGER))
                j = plant.AddJoint(PrismaticJoint(f"{name}_finger{k}", body.body_frame(), finger.body_frame(),
                                                  [sign, 0.0, 0.0]))
                j.set_position_limits([0.0], [0.5 * g.max_width])
                act = plant.AddJointActuator(f"{name}_finger{k}", j, self.scene.controller.finger_force_limit)
                act.set_controller_gains(PdControllerGains(p=e.finger_kp, d=e.finger_kd))
                fingers.append(finger)
                fjoints.append(j)
            self._grippers.append(body)
            self._fingers.append(fingers)
            self._finger_joints.append(fjoints)
            self._gripper_geoms.append(geoms)

    def _add_arms(self, plant, world, shoe_body) -> list:
        """With arms: per side the robot's URDF, its base welded on a pedestal, a PD-servoed actuator per joint, the
        gripper welded at the flange. The pedestals' collision geometries (on the shoe's static body)."""
        self._arm_instances, self._arm_bodies, self._arm_joints = [], [], []
        if self.arms is None:
            return []
        model, pedestals = self.arms.arm, []
        text = _drake_urdf(model.urdf)
        F = RigidTransform(model.flange_to_gripper())
        for side, name in enumerate(NAMES):
            with _quiet_drake():        # the URDF's massless base link (welded) draws a warning: not news
                inst = Parser(plant, f"{name}_arm").AddModelsFromString(text, "urdf")[0]
            base = model.bases[name]
            joints = [plant.GetJointByName(j.name, inst) for j in model.joints]
            bodies = [plant.GetBodyByName(joints[0].parent_body().name(), inst)] + [j.child_body() for j in joints]
            plant.WeldFrames(world.body_frame(), bodies[0].body_frame(), RigidTransform(base))
            plant.WeldFrames(bodies[-1].body_frame(), self._grippers[side].body_frame(), F)
            for j, torque in zip(joints, model.max_torque):
                act = plant.AddJointActuator(f"{name}_arm_{j.name()}", j, float(torque))
                act.set_controller_gains(PdControllerGains(p=SERVO_KP, d=SERVO_KV))
                act.set_default_rotor_inertia(ROTOR_INERTIA)
            plant.set_gravity_enabled(inst, False)
            h = 0.5 * base[2, 3]
            if h > 0:
                pedestals.append(_geometry(plant, shoe_body, RigidTransform([base[0, 3], base[1, 3], h]),
                                           Box(2 * PEDESTAL_HALF_WIDTH, 2 * PEDESTAL_HALF_WIDTH, 2 * h),
                                           f"{name}_pedestal", self.scene.shoe.friction, palette.CONNECTOR))
            self._arm_instances.append(inst)
            self._arm_bodies.append(bodies)
            self._arm_joints.append(joints)
        return pedestals

    # --- ShoeSystem ----------------------------------------------------------------
    @property
    def info(self) -> SystemInfo:
        extras = dataclasses.asdict(self.engine)
        del extras["timestep"]
        return SystemInfo("drake", version("drake"), self.dt, extras=extras)

    # --- engine hooks --------------------------------------------------------------
    def restore_world(self):
        self.context.SetTimeStateAndParametersFrom(self._built)
        self._failure = ""

    def place_lace(self, arm, offsets, rest):
        la, side, pc = self.scene.lace, SIDES[arm], self.plant_context
        R = RotationMatrix(RollPitchYaw(*[float(v) for v in offsets[3:]])).multiply(_anchor_rotation(side))
        p = np.array([0.0, side * la.anchor_y, la.anchor_z]) + offsets[:3]
        self.plant.SetFreeBodyPose(pc, self._lace_bodies[arm][0], RigidTransform(R, p))
        Rm = R.matrix()
        q = (hanging_angles(Rm, len(la.link_lengths)) if rest is None
             else angles_towards(Rm, rest.directions, rest.bounds))
        for j, a in zip(self._lace_joints[arm], q):
            j.set_angle(pc, float(a))
            j.set_angular_rate(pc, 0.0)

    def lace_joint_positions(self, arm):
        return self.plant.GetPositions(self.plant_context)[self._lace_q_index[arm]]

    def scale_lace_velocities(self, factor):
        v = self.plant.GetVelocities(self.plant_context)
        for idx in self._lace_v_index:
            v[idx] *= factor
        self.plant.SetVelocities(self.plant_context, v)

    def place_grippers(self):
        g, pc = self.scene.gripper, self.plant_context
        if self.arms is not None:           # the arms at their start; the flanges hold the grippers
            self.arms.reset()
            for joints, q in zip(self._arm_joints, self.arms.start):
                for j, qi in zip(joints, q):
                    j.set_angle(pc, float(qi))
                    j.set_angular_rate(pc, 0.0)
            self._servo_arms(self.arms.start, np.zeros_like(self.arms.start))
        for arm, pos in enumerate((g.left_position, g.right_position)):
            if self.arms is None:
                self.plant.SetFreeBodyPose(pc, self._grippers[arm], RigidTransform(self._grip_R[arm], list(pos)))
            for j in self._finger_joints[arm]:
                j.set_translation(pc, 0.5 * g.start_width)
                j.set_translation_rate(pc, 0.0)
            self._pids[arm].reset()
        self._servo_fingers()
        if self.arms is None:
            self._apply_pid()
        self.simulator.Initialize()

    def apply_setpoints(self):
        self._servo_fingers()
        if self.arms is not None:
            self._servo_arms(*self.arms.command(self.setpoints))

    def _servo_fingers(self):
        for port, sp in zip(self._desired_ports, self.setpoints):
            half = 0.5 * sp.current[3]
            port.FixValue(self.plant_context, np.array([half, half, 0.0, 0.0]))

    def _servo_arms(self, q, qd):
        """The arms' joint servos' targets: positions q and rates qd, (2, n)."""
        for port, qs, qds in zip(self._arm_ports, q, qd):
            port.FixValue(self.plant_context, np.concatenate([qs, qds]))

    def _apply_pid(self):
        """The spatial-force PID toward each setpoint, as externally applied spatial forces at the body origin."""
        plant, pc, forces = self.plant, self.plant_context, []
        for arm, sp in enumerate(self.setpoints):
            body = self._grippers[arm]
            X = plant.EvalBodyPoseInWorld(pc, body)
            V = plant.EvalBodySpatialVelocityInWorld(pc, body)
            q = X.rotation().ToQuaternion()
            force, torque = self._pids[arm](X.translation(), (q.x(), q.y(), q.z(), q.w()),
                                            V.translational(), V.rotational(), sp.current[:3], self._grip_quat[arm])
            f = ExternallyAppliedSpatialForce()
            f.body_index = body.index()
            f.p_BoBq_B = np.zeros(3)
            f.F_Bq_W = SpatialForce(np.asarray(torque, dtype=float), np.asarray(force, dtype=float))
            forces.append(f)
        self._force_port.FixValue(pc, forces)

    def advance(self, steps):
        """The PID's forces every physics step; a solver that fails is remembered as divergence, and the
        physics stops there."""
        for _ in range(steps):
            if self._failure:
                return
            if self.arms is None:
                self._apply_pid()
            try:
                self.simulator.AdvanceTo(self.context.get_time() + self.dt)
            except RuntimeError as exc:
                self._failure = f"Drake's solver failed: {str(exc).splitlines()[0]}"
                return
            self._time += self.dt

    def gripper_speeds_squared(self):
        if self.arms is not None:
            speeds = [self.plant.EvalBodySpatialVelocityInWorld(self.plant_context, b).translational()
                      for b in self._grippers]
            return [float(v @ v) for v in speeds]
        v = self.plant.GetVelocities(self.plant_context)
        return [float(v[i:i + 3] @ v[i:i + 3]) for i in self._grip_v_index]

    def divergence_screen(self, interval):
        """Every update, cheaply: a finite state, gripper speeds and lace joint rates within bounds."""
        if self._failure:
            return self._failure
        v = self.plant.GetVelocities(self.plant_context)
        if not np.all(np.isfinite(v)):
            return "state is not finite"
        vmax2 = self.scene.sim.max_speed ** 2
        for name, s2 in zip(NAMES, self.gripper_speeds_squared()):
            if s2 > vmax2:
                return f"{name} gripper diverged: speed {math.sqrt(s2):.3g} m/s"
        for name, idx in zip(NAMES, self._lace_v_index):
            rate = float(np.abs(v[idx]).max())
            if rate > self._rate_limit:
                return f"{name} lace diverged: a joint turning at {rate:.3g} rad/s"
        return ""

    def divergence(self) -> str:
        """The solver's failure, a finite state, every body slower than sim.max_speed, links joined."""
        reason = self.divergence_screen(0.0)
        if reason:
            return reason
        vmax = self.scene.sim.max_speed
        for name, bodies in zip(NAMES, self._lace_bodies):
            for i, b in enumerate(bodies):
                speed = np.linalg.norm(self.plant.EvalBodySpatialVelocityInWorld(self.plant_context, b).translational())
                if speed > vmax:
                    return f"{name} lace diverged: link {i} speed {speed:.3g} m/s"
        return self.lace_defect()

    # --- reading the state -----------------------------------------------------------
    def lace_links(self, lace):
        pc = self.plant_context
        poses = [self.plant.EvalBodyPoseInWorld(pc, b) for b in self._lace_bodies[0 if lace == "left" else 1]]
        return (np.array([X.translation() for X in poses]), np.array([X.rotation().matrix() for X in poses]))

    def gripper_state(self):
        pc = self.plant_context
        poses = [self.plant.EvalBodyPoseInWorld(pc, b) for b in self._grippers]
        widths = [sum(j.get_translation(pc) for j in js) for js in self._finger_joints]
        targets = [sp.goal for sp in self.setpoints]
        return (np.array([X.translation() for X in poses]), np.array([X.rotation().matrix() for X in poses]),
                np.array(widths), np.array(targets))

    def _contact_results(self):
        return self.plant.get_contact_results_output_port().Eval(self.plant_context)

    def contacts(self) -> int:
        return self._contact_results().num_point_pair_contacts()

    def _pairs(self):
        """Per gripper-lace contact: (gripper, lace, normal force in N)."""
        res, owner = self._contact_results(), self._owner
        for i in range(res.num_point_pair_contacts()):
            info = res.point_pair_contact_info(i)
            a, b = owner.get(info.bodyA_index(), 0), owner.get(info.bodyB_index(), 0)
            lo, hi = min(a, b), max(a, b)
            if lo in (1, 2) and hi in (3, 4):
                normal = abs(float(info.contact_force() @ info.point_pair().nhat_BA_W))
                yield lo - 1, hi - 3, normal

    def gripper_lace_contacts(self):
        out = np.zeros((2, 2), dtype=bool)
        for g, lace, _ in self._pairs():
            out[g, lace] = True
        return out

    def gripper_lace_forces(self):
        out = np.zeros((2, 2))
        for g, lace, f in self._pairs():
            out[g, lace] += f
        return out

    def penetration(self) -> float:
        res = self._contact_results()
        return max([0.0] + [res.point_pair_contact_info(i).point_pair().depth
                            for i in range(res.num_point_pair_contacts())])

    def save_state(self):
        """A branch point: Drake's whole context (its sampled contact results included) and the controllers'."""
        return (self.context.Clone(), self._time, self._failure,
                [(sp.state(), list(pid.integral)) for sp, pid in zip(self.setpoints, self._pids)],
                None if self.arms is None else self.arms.state())

    def restore_state(self, state) -> None:
        context, t, failure, ctrl, arms = state
        self.context.SetTimeStateAndParametersFrom(context)
        self._time, self._failure = t, failure
        for sp, pid, (sp_state, integral) in zip(self.setpoints, self._pids, ctrl):
            sp.set_state(sp_state)
            pid.integral = list(integral)
        self._servo_fingers()
        if arms is not None:
            self.arms.restore(arms)
            self._servo_arms(self.arms.q, self.arms.ik.qd.reshape(2, -1))
        self.simulator.Initialize()

    def render(self, width=640, height=480, camera=None) -> np.ndarray:
        """Drake's VTK renderer, offscreen (EGL): the scene from PyBullet's yaw / pitch / distance camera."""
        cam = {**DEFAULT_CAMERA, **(camera or {})}
        yaw, pitch = math.radians(cam["yaw"] + 90.0), math.radians(cam["pitch"])
        forward = np.array([math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)])
        eye = np.asarray(cam["target"], dtype=float) - cam["distance"] * forward
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        X_WC = RigidTransform(RotationMatrix(np.column_stack([right, down, forward])), eye)
        core = RenderCameraCore("vtk", CameraInfo(width, height, math.radians(50.0)), ClippingRange(0.05, 10.0),
                                RigidTransform())
        query = self.scene_graph.get_query_output_port().Eval(self.sg_context)
        try:
            if self._render_error:
                raise RuntimeError(self._render_error)
            image = query.RenderColorImage(ColorRenderCamera(core, False), self.scene_graph.world_frame_id(), X_WC)
        except RuntimeError as exc:
            raise RuntimeError(f"Drake cannot render offscreen (VTK on EGL): {str(exc).splitlines()[0]}") from exc
        return np.array(image.data[:, :, :3], dtype=np.uint8)


@contextlib.contextmanager
def _quiet_drake():
    """Drake's warnings off (errors still shown) for a call whose warnings are known and harmless."""
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _offset_frame(name, body, p):
    return FixedOffsetFrame(name, body.body_frame(), RigidTransform(list(p)))


def _geometry(plant, body, X, shape, name, friction, rgba):
    """A shape on `body` that collides and is seen; its collision geometry's id."""
    plant.RegisterVisualGeometry(body, X, shape, name, np.array(rgba, dtype=float))
    return plant.RegisterCollisionGeometry(body, X, shape, name, CoulombFriction(friction, friction))


def _xyzw(R: RotationMatrix):
    q = R.ToQuaternion()
    return (q.x(), q.y(), q.z(), q.w())
