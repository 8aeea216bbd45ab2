# dynval corpus, round 2: a sweep setting gravity of 1e308 m/s^2 (every case failed on it, after the cluster
# started, instead of the spec being refused)
robots: [paper-2r]
trajectories: [paper-path]
settings: {gravity: [[1.0e+308, 0, 0]]}
references: [rnea]
methods: [kinetostatics]
