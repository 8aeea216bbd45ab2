# dynval corpus, round 2: a quintic lasting 1e308 s (its derivatives underflow, its time grid is meaningless)
kind: quintic
name: forever
duration: 1.0e+308
samples: 11
start: {joint_A: 0.1, joint_B: 0.5}
goal: {joint_A: 0.6, joint_B: 1.0}
