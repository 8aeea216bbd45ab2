kind: quintic
name: panda-reach
duration: 2.0
samples: 101
start: {panda_joint1: 0.0, panda_joint2: -0.5, panda_joint3: 0.0, panda_joint4: -2.0, panda_joint5: 0.0, panda_joint6: 1.5, panda_joint7: 0.7, panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}
goal: {panda_joint1: 1.0, panda_joint2: 0.3, panda_joint3: 0.5, panda_joint4: -1.2, panda_joint5: 0.6, panda_joint6: 2.2, panda_joint7: -0.3, panda_finger_joint1: 0.035, panda_finger_joint2: 0.035}
