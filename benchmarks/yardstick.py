"""Fixed pure-engine loops, one per backend, to measure the host's speed beside lacectl's rates.

This host's speed moves 2 to 3x between days, quiet or not. Each function here runs a scene that never changes
with lacectl (defined here, not from SceneConfig), in the engine alone, best of `repeats`, and returns its
real-time factor. A lacectl rate divided by its engine's yardstick, both measured in the same run, compares
across days where the bare rates do not.
"""
import math
import os
import time

CHAIN = 20      # links of the yardstick chain; its 40 hinges are about half a shoe's lace joints
MIN_WALL = 0.5  # s of wall time each repeat fills (MuJoCo's scene alone runs in 14 ms; before December 22, one call)


def host_load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def _best(run, repeats, sim_seconds, min_wall=MIN_WALL):
    """The real-time factor of `run` (sim_seconds of the scene each call), best of `repeats`; each repeat calls it as
    often as fills `min_wall` seconds (counted from the last warm-up call), so that one repeat is not a few
    milliseconds that a timer tick or the processor's clock ramp decides. Calls for 2 x min_wall first, untimed: an
    engine's first second in a process runs slower (Drake's yardstick read 1.36x in its first run in a process and
    1.75x in its second)."""
    start = time.perf_counter()
    while True:
        t = time.perf_counter()
        run()
        once = time.perf_counter() - t
        if t + once - start >= 2 * min_wall:
            break
    calls = max(1, math.ceil(min_wall / max(once, 1e-9)))
    walls = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            run()
        walls.append((time.perf_counter() - t) / calls)
    return sim_seconds / min(walls)


def mujoco_yardstick(repeats=3) -> dict:
    """A 20-capsule chain of hinge pairs, pinned at one end, swinging onto a plane: 2 s at 5 ms, Newton, dense."""
    import mujoco
    body, tail = "", ""
    for i in range(CHAIN):
        body += (f'<body pos="{0.05 if i else 0} 0 {0.6 if i == 0 else 0}"><joint axis="0 1 0" range="-1 1"/>'
                 f'<joint axis="0 0 1" range="-1 1"/><geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.005" '
                 f'mass="0.002"/>')
        tail += "</body>"
    model = mujoco.MjModel.from_xml_string(
        f'<mujoco><option timestep="0.005" integrator="implicitfast" jacobian="dense"/><compiler autolimits="true"/>'
        f'<worldbody><geom type="plane" size="2 2 0.1"/>{body}{tail}</worldbody></mujoco>')
    data = mujoco.MjData(model)

    def run():
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data, nstep=400)
    return {"what": "MuJoCo: a 20-link capsule chain swinging onto a plane, 5 ms",
            "real_time_factor": _best(run, repeats, 2.0)}


def pybullet_yardstick(repeats=3) -> dict:
    """30 of pybullet_data's small cubes dropped in a pile on its plane: 1 s at 1 ms, 50 solver iterations."""
    import pybullet as pb
    import pybullet_data
    cid = pb.connect(pb.DIRECT)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)

    def run():
        pb.resetSimulation(physicsClientId=cid)
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        pb.setPhysicsEngineParameter(fixedTimeStep=0.001, numSolverIterations=50, physicsClientId=cid)
        pb.loadURDF("plane.urdf", physicsClientId=cid)
        for i in range(30):
            pb.loadURDF("cube_small.urdf", [0.02 * (i % 3), 0.02 * (i % 5), 0.05 + 0.06 * i], physicsClientId=cid)
        for _ in range(1000):
            pb.stepSimulation(physicsClientId=cid)
    try:
        return {"what": "PyBullet: 30 small cubes dropped on a plane, 1 ms",
                "real_time_factor": _best(run, repeats, 1.0)}
    finally:
        pb.disconnect(cid)


def drake_yardstick(repeats=3) -> dict:
    """10 boxes dropped in a stack on a half space: 0.5 s of a discrete MultibodyPlant at 1 ms (SAP)."""
    import numpy as np
    from pydrake.geometry import Box, HalfSpace
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.001)
    friction = CoulombFriction(0.5, 0.5)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground", friction)
    bodies = []
    for i in range(10):
        b = plant.AddRigidBody(f"box{i}", SpatialInertia.SolidBoxWithMass(0.1, 0.05, 0.05, 0.05))
        plant.RegisterCollisionGeometry(b, RigidTransform(), Box(0.05, 0.05, 0.05), f"box{i}", friction)
        bodies.append(b)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()

    def run():
        context.SetTime(0.0)
        pc = plant.GetMyMutableContextFromRoot(context)
        for i, b in enumerate(bodies):
            plant.SetFreeBodyPose(pc, b, RigidTransform([0.01 * i, 0.0, 0.03 + 0.06 * i]))
        plant.SetVelocities(pc, np.zeros(plant.num_velocities()))
        simulator.Initialize()
        simulator.AdvanceTo(0.5)
    return {"what": "Drake: 10 boxes dropped in a stack on a half space, 1 ms",
            "real_time_factor": _best(run, repeats, 0.5)}


YARDSTICKS = {"mujoco": mujoco_yardstick, "pybullet": pybullet_yardstick, "drake": drake_yardstick}


def yardstick(backend: str, repeats: int = 3) -> dict:
    """The engine's yardstick; for a backend without one here, the ratio is NaN and says so."""
    if backend not in YARDSTICKS:
        return {"what": f"no yardstick for {backend!r} in benchmarks/yardstick.py", "real_time_factor": float("nan")}
    return YARDSTICKS[backend](repeats)

if __name__ == "__main__":
    print(f"host load {host_load()}")
    for name, fn in YARDSTICKS.items():
        r = fn()
        print(f"{name}: {r['real_time_factor']:.1f}x real time ({r['what']})")
