# dynval corpus, round 2: a sweep robot whose closure file (made by the test's setup) is a FIFO: it was said
# not to exist
robots: [{robot: paper-6r2t, closures: loop.yaml}]
trajectories: [paper-path]
references: [constraint]
methods: [kinetostatics]
