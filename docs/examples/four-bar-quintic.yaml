# A trajectory of the four-bar's actuated joint only (docs/trajectory-spec.md, "A closed loop"): the crank
# turns from 0.2 to 1.5 rad in 1.5 s, rest to rest; the coupler and the rocker follow through the loop.
kind: quintic
name: crank-sweep
duration: 1.5
samples: 61
start: {joint_crank: 0.2}
goal: {joint_crank: 1.5}
