# dynval bad-input corpus: quintic spec whose start and goal lack joint_B
kind: quintic
name: reach
duration: 2.0
samples: 51
start: {joint_A: 0.0}
goal: {joint_A: 1.0}
