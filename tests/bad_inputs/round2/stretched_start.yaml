# dynval corpus, round 2 (a valid input): a quintic starting at the 2R arm's stretched pose q = (0, 0),
# where method 1's premise has no speed along the path (was: LinAlgError: Singular matrix)
kind: quintic
name: from-stretched
duration: 1.0
samples: 11
start: {joint_A: 0.0, joint_B: 0.0}
goal: {joint_A: 0.6, joint_B: 1.0}
