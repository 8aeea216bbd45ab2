# dynval bad-input corpus: pin_D names frame D_prime, which the 6R2T URDF does not have
schema: dynval.closures/1
closures:
  - name: pin_D
    type: planar-pin
    frame1: D_prime    # no such frame in the URDF
    frame2: rod3_tip   # tip of rod 3 (actuator 3, from G on the ground)
    axis: [0, 0, 1]
    actuated: [joint_L3]
  - name: pin_F
    type: planar-pin
    frame1: F          # on link 2, BF = 1.5 m
    frame2: rod4_tip   # tip of rod 4 (actuator 4, from E on link 1)
    axis: [0, 0, 1]
    actuated: [joint_L4]
