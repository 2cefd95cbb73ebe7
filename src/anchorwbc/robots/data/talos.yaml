# PAL Robotics Talos (example-robot-data talos_reduced.urdf), grippers locked: 30 joints.
# Masses, inertias, limits from the URDF; sole rectangle as in TSID's Talos demos
# (lxp 0.10, lxn 0.11, lyp = lyn = 0.069, 0.107 m below the ankle).
name: talos
model: example-robot-data:talos_data/robots/talos_reduced.urdf
floating_base: base_link
torso: torso_2_link
feet:
  left: {body: leg_left_6_link, center: [-0.005, 0.0, -0.107], size: [0.21, 0.138]}
  right: {body: leg_right_6_link, center: [-0.005, 0.0, -0.107], size: [0.21, 0.138]}
contact: box
lock: {gripper_left_joint: 0.0, gripper_right_joint: 0.0}
posture:  # PAL's half-sitting posture (soles flat)
  leg_left_3_joint: -0.411354
  leg_left_4_joint: 0.859395
  leg_left_5_joint: -0.448041
  leg_right_3_joint: -0.411354
  leg_right_4_joint: 0.859395
  leg_right_5_joint: -0.448041
  torso_2_joint: 0.006761
  arm_left_1_joint: 0.25847
  arm_left_2_joint: 0.173046
  arm_left_4_joint: -0.525366
  arm_left_7_joint: 0.1
  arm_right_1_joint: -0.25847
  arm_right_2_joint: -0.173046
  arm_right_4_joint: -0.525366
  arm_right_7_joint: 0.1
armature: {per_effort: 3.0e-4}  # Valkyrie's rule (no rotor data in the URDF)
defaults:
  # Valkyrie's gait and stand target scaled by the nominal CoM height ratio h / 0.951 m
  # (lengths only; timing unchanged); step width = the nominal distance between the soles
  gait: {step_length: 0.46, step_width: 0.17, com_height: 0.86, apex_height: 0.092}
  stand_target: [-0.0092, 0.0461, 0.783]
  fall: {min_pelvis_height: 0.55, max_tilt: 1.0}
  gain_rule: mass
