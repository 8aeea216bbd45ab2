# dynval bad-input corpus: a YAML tag that would run a shell command under yaml.load (not safe_load)
kind: quintic
name: !!python/object/apply:os.system ["echo pwned > pwned.txt"]
duration: 2.0
samples: 51
start: {joint_A: 0.0, joint_B: 0.0}
goal: {joint_A: 1.0, joint_B: 0.5}
