# Loop closures of the 6R2T arm (paper_6r2t_uniform.urdf; geometry in docs/paper-6r2t.md).
# URDF describes the spanning tree; these pins close its two loops. dynval.closures reads this file.
#
# Each closure pins the origin of frame2 to the origin of frame1 (both are frames of the URDF):
#   type planar-pin: a revolute pin in a plane; only the two position rows orthogonal to `axis`
#                    (the pin axis, in frame1's coordinates) are constraints (the third is identically
#                    zero for planar motion and is dropped);
#   type point:      all three position rows (a spherical joint).
#   actuated:        the joints of this loop that carry a drive (every other joint is passive).
#   near:            a pose near the assembly mode the arm is built in (rad), where Newton starts when a
#                    trajectory gives only the actuator lengths: the paper's elbow-up branch (link 1 above
#                    the x-axis, link 2 turned down from it: joint_B < 0), the joint ranges along its path.
schema: dynval.closures/1
closures:
  - name: pin_D
    type: planar-pin
    frame1: D          # on link 1, AD = 3 m
    frame2: rod3_tip   # tip of rod 3 (actuator 3, from G on the ground)
    axis: [0, 0, 1]
    actuated: [joint_L3]
    near: {joint_A: 0.9, joint_G: 1.5}
  - name: pin_F
    type: planar-pin
    frame1: F          # on link 2, BF = 1.5 m
    frame2: rod4_tip   # tip of rod 4 (actuator 4, from E on link 1)
    axis: [0, 0, 1]
    actuated: [joint_L4]
    near: {joint_B: -1.0, joint_E: -0.45}
