# Unitree G1, 29 actuated joints, no hands (example-robot-data g1_29dof_rev_1_0.urdf).
# Masses, inertias, limits from the URDF; sole rectangle from the URDF's four contact
# spheres (x -0.05..0.12, y +-0.025..0.03, z -0.03 - 0.005 radius in the ankle-roll frame).
name: g1
model: example-robot-data:g1_description/urdf/g1_29dof_rev_1_0.urdf
floating_base: pelvis
torso: torso_link
feet:
  left: {body: left_ankle_roll_link, center: [0.035, 0.0, -0.035], size: [0.17, 0.06]}
  right: {body: right_ankle_roll_link, center: [0.035, 0.0, -0.035], size: [0.17, 0.06]}
contact: box
posture:  # knees bent, soles flat: ankle pitch = -(hip pitch + knee)
  left_hip_pitch_joint: -0.3
  left_knee_joint: 0.6
  left_ankle_pitch_joint: -0.3
  right_hip_pitch_joint: -0.3
  right_knee_joint: 0.6
  right_ankle_pitch_joint: -0.3
  left_shoulder_roll_joint: 0.2
  right_shoulder_roll_joint: -0.2
  left_elbow_joint: 0.6
  right_elbow_joint: 0.6
armature: {per_effort: 3.0e-4}  # Valkyrie's rule (no rotor data in the URDF)
defaults:
  # Valkyrie's gait and stand target scaled by the nominal CoM height ratio h / 0.951 m
  # (lengths only; timing unchanged); step width = the nominal distance between the soles
  gait: {step_length: 0.35, step_width: 0.237, com_height: 0.66, apex_height: 0.07}
  stand_target: [-0.0071, 0.0355, 0.604]
  fall: {min_pelvis_height: 0.4, max_tilt: 1.0}
  gain_rule: mass
