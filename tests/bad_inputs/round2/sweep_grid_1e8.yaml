# dynval corpus, round 2: a trajectory grid of 10,000 x 10,000 = 1e8 points (built whole before any check)
robots: [paper-2r]
trajectories:
  - kind: quintic
    name: r
    duration: 1
    samples: 11
    start: {joint_A: 0.1, joint_B: 0.5}
    goal: {joint_A: 0.6, joint_B: 1.0}
    vary:
      duration: {from: 1.0, to: 2.0, num: 10000}
      samples: {from: 3, to: 10002, num: 10000}
