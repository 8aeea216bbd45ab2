# dynval corpus, round 2: a three-case sweep run again into a folder of its own whose cases' result.json
# are text nested 200,000 deep, a FIFO and a 20 GB sparse file (read whole before: RecursionError, a hang,
# an out-of-memory kill). They are not results: the three cases are computed again.
robots: [paper-2r]
trajectories:
  - kind: quintic
    name: r
    duration: 1
    samples: 5
    start: {joint_A: 0.1, joint_B: 0.5}
    goal: {joint_A: 0.6, joint_B: 1.0}
    vary: {duration: [1.0, 1.5, 2.0]}
references: [rnea]
methods: [method1]
