# A rest-to-rest reach of the UR5 (example-robot-data's `ur5`) in 2 s (docs/trajectory-spec.md, kind: quintic):
#   dynval validate ur5 --trajectory docs/examples/ur5-quintic.yaml --out report
# Angles in rad, every joint of the arm by name (Pinocchio's order does not matter here).
kind: quintic
name: ur5-reach
duration: 2.0          # s
samples: 41            # instants 0, 0.05, ..., 2.0 s
start: {shoulder_pan_joint: 0.0, shoulder_lift_joint: -1.2, elbow_joint: 1.0,
        wrist_1_joint: -0.5, wrist_2_joint: 0.3, wrist_3_joint: 0.0}
goal:  {shoulder_pan_joint: 1.1, shoulder_lift_joint: -0.6, elbow_joint: 1.6,
        wrist_1_joint: 0.2, wrist_2_joint: -0.4, wrist_3_joint: 0.8}
