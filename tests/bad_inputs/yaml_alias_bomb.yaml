# dynval bad-input corpus: a YAML alias bomb in a number field (9 levels of 9 aliases: 9**9 strings if expanded)
kind: quintic
name: bomb
duration: 2.0
samples: 51
goal: {joint_A: 1.0, joint_B: 0.5}
start:
  joint_B: 0.0
  joint_A:
    - &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
    - &l1 [*l0,*l0,*l0,*l0,*l0,*l0,*l0,*l0,*l0]
    - &l2 [*l1,*l1,*l1,*l1,*l1,*l1,*l1,*l1,*l1]
    - &l3 [*l2,*l2,*l2,*l2,*l2,*l2,*l2,*l2,*l2]
    - &l4 [*l3,*l3,*l3,*l3,*l3,*l3,*l3,*l3,*l3]
    - &l5 [*l4,*l4,*l4,*l4,*l4,*l4,*l4,*l4,*l4]
    - &l6 [*l5,*l5,*l5,*l5,*l5,*l5,*l5,*l5,*l5]
    - &l7 [*l6,*l6,*l6,*l6,*l6,*l6,*l6,*l6,*l6]
    - &l8 [*l7,*l7,*l7,*l7,*l7,*l7,*l7,*l7,*l7]
