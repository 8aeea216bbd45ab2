# dynval bad-input corpus: a spec kind that does not exist
kind: spline-through-points
name: x
