# dynval corpus, round 2: a duration range from -1.7e308 to 1.7e308 (to - from overflows: nan was reported)
robots: [paper-2r]
trajectories:
  - kind: quintic
    name: r
    duration: 1
    samples: 11
    start: {joint_A: 0.1, joint_B: 0.5}
    goal: {joint_A: 0.6, joint_B: 1.0}
    vary: {duration: {from: -1.7e+308, to: 1.7e+308, num: 3}}
