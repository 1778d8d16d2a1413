# Teach run of paper 001 on object 2: as on object 1 (same start, depth and speed), over 110 mm
# (1100 steps; the paper's object 2 had 1098). The shipped demonstration is
# config/demonstrations/object2.npz.
experiment:
  ros__parameters:
    extends: experiments/jacobian_teach_object1.yaml
    name: jacobian_teach_object2
    duration_s: 12.5

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object2.yaml

pad_teacher:
  ros__parameters:
    motion:
      length_m: 0.110
