# The loop of four-bar.urdf (dynval closure file, docs/closure-file.md): the origin of rocker_tip is pinned
# to the origin of coupler_tip by a revolute pin about the links' common axis (y in coupler_tip's frame).
# The crank is driven; the coupler's and the rocker's joints are passive. `near` picks the assembly mode
# with C above the ground line (the other one mirrors it below).
schema: dynval.closures/1
closures:
  - name: pin_C
    type: planar-pin
    frame1: coupler_tip
    frame2: rocker_tip
    axis: [0, 1, 0]
    actuated: [joint_crank]
    near: {joint_B: 0.7, joint_rocker: 1.55}
