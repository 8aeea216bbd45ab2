# dynval bad-input corpus: pin_CD pins C (link 2's tip) to D (on link 1), at least 2 m apart in every pose
schema: dynval.closures/1
closures:
  - name: pin_D
    type: planar-pin
    frame1: D          # on link 1, AD = 3 m
    frame2: rod3_tip   # tip of rod 3 (actuator 3, from G on the ground)
    axis: [0, 0, 1]
    actuated: [joint_L3]
  - name: pin_CD
    type: planar-pin
    frame1: C          # tip of link 2
    frame2: D          # on link 1: |CD| >= BC - (AB - AD) = 2 m in every pose
    axis: [0, 0, 1]
    actuated: [joint_L4]
