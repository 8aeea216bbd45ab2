# dynval bad-input corpus: an alias inside its own anchor: a list that contains itself
kind: quintic
name: loop
duration: 2.0
samples: 51
start: {joint_A: &a [0.0, *a], joint_B: 0.0}
goal: {joint_A: 1.0, joint_B: 0.5}
