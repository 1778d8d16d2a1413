# Teach run on object 3 (beads of one height and varied sizes): as on object 1 (same start,
# depth and speed), over 110 mm (1100 steps). The shipped demonstration is
# config/demonstrations/object3.npz.
experiment:
  ros__parameters:
    extends: experiments/jacobian_teach_object1.yaml
    name: jacobian_teach_object3
    duration_s: 12.5

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object3.yaml

pad_teacher:
  ros__parameters:
    motion:
      length_m: 0.110
