# dynval corpus, round 2: a lognormal perturbation of sigma 1e3, written as YAML 1.2 writes a float (YAML 1.1
# read '1e3' as a string: "must be a number, got '1e3'"); its draws e^(1e3 z) overflowed (numpy's warning,
# an internal error)
robots: [paper-2r]
trajectories: [paper-path]
perturbations: [{kind: random, seed: 1, count: 2, mass: {distribution: lognormal, median: 1, sigma: 1e3}}]
references: [rnea]
methods: [kinetostatics]
