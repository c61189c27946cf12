# Two KUKA LBR iiwa 14 R820 arms, each carrying the scene's parallel-jaw gripper at its flange (issue 29).
# The kinematics come from a maintained package, not from here: pybullet_data's kuka_iiwa/model.urdf (the
# lbr_iiwa description of Krug and Stoyanov, Orebro University, BSD-3-Clause; shoulder 0.36 m, upper arm
# 0.42 m, forearm 0.40 m: the iiwa 14 R820's). What the URDF does not say right is stated here, with its source.
model:
  package: pybullet_data
  file: kuka_iiwa/model.urdf
  flange_link: lbr_iiwa_link_7
  # m along link 7's z from its frame to the flange face (KUKA's 0.126 m wrist-to-flange less the URDF's 0.081)
  flange_offset: 0.045
# KUKA's datasheet (LBR iiwa 14 R820): the URDF's 10 rad/s for every joint is a placeholder
max_joint_speed_deg: [85, 85, 100, 75, 130, 135, 135]
# not published by KUKA; a conservative figure for a smooth trajectory (Drake's iiwa examples use about this)
max_joint_acceleration: 10.0     # rad/s^2, every joint
joint_limit_margin_deg: 2.0      # kept from the URDF's (= KUKA's) position limits
max_joint_torque: [320, 320, 176, 176, 110, 40, 40]   # N m, KUKA's datasheet
# Link volumes as capsules (for the arms' distance to each other and to the shoe), each between two points of the
# chain: a joint's origin, numbered from 0 (joint 1, 0.1575 m above the base), or the flange face. Radii from the
# iiwa's link diameters (about 0.13 m at the shoulder, 0.11 m at the wrist).
capsules:
  - {from: 0, to: 1, radius: 0.08}        # joint 1 to the shoulder (joint 2)
  - {from: 1, to: 3, radius: 0.075}       # shoulder to elbow (joint 4)
  - {from: 3, to: 5, radius: 0.065}       # elbow to wrist (joint 6)
  - {from: 5, to: flange, radius: 0.055}  # wrist to the flange
# The arms' bases: on 0.275 m pedestals 0.2 m beyond the shoe's ends, the left arm's off the toe (+x) on the left
# lace's side, the right arm's off the heel, joint 1's zero facing along the shoe (the scene is symmetric under a
# half turn about z, and so are they). Chosen so that the wrist centres of every shipped demonstration's setpoints
# (the gripper fixed in the scene's orientation) lie 0.48 to 0.74 m from the shoulder, inside the 0.45 to 0.78 m
# the iiwa reaches with its elbow (joint 4) within 120 - 2 degrees and short of straight: the best of a grid over
# the base's position, `python benchmarks/arm_bases.py`. With the bases either side of the shoe (x = 0) no
# position keeps every setpoint in that band (the best misses it by 25 mm).
bases:
  left: {position: [0.45, -0.2, 0.275], yaw_deg: 180}
  right: {position: [-0.45, 0.2, 0.275], yaw_deg: 0}
# the configuration the differential IK's posture term pulls towards and the start pose's IK starts from
home_deg: [0, 30, 0, -90, 0, -30, 0]
# Where the arms start in a simulation with arms (scene.robot.kind: iiwa), as seeds: each arm's IK of its gripper's
# start pose is solved from these, so that every scene takes the same branch of the arm's redundancy and wrist. They
# are lacectl.run.feasibility.start_configuration's choice for the default scene along the whole shipped open-loop
# demonstration (every IK solution from a grid of seeds, the one with the most joint margin along all 15 moves), to
# 0.001 deg. Chosen along the lift alone, the right wrist (joint 7) runs into its limit in the next move, the lift to
# 1.05 m (measured: every closed-loop full tie on MuJoCo stopped there).
start_deg:
  left: [70.184, 82.641, -58.657, -97.906, -24.245, 73.989, 36.569]
  right: [29.856, 59.704, -0.963, -97.895, 114.818, -107.694, 69.174]
