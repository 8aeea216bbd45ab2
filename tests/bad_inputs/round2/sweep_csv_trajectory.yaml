# dynval corpus, round 2: a sweep whose CSV trajectory (made by the test's setup) is a 20 GB sparse file: its
# sha256 for the case key was taken of the whole file (a MemoryError, or the out-of-memory killer)
robots: [paper-2r]
trajectories: [{kind: csv, path: big.csv}]
references: [rnea]
methods: [kinetostatics]
