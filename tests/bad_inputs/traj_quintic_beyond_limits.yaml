# dynval bad-input corpus: the goal of joint_A (4 rad) is beyond its URDF limit (pi)
kind: quintic
name: too-far
duration: 2.0
samples: 51
start: {joint_A: 0.0, joint_B: 0.0}
goal: {joint_A: 4.0, joint_B: 0.5}
