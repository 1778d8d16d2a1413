# The servo on object 3 (beyond the paper; never used for tuning): the same servo and initial
# Jacobian as on objects 1 and 2, on a pattern that only bead sizes tell apart.
experiment:
  ros__parameters:
    extends: experiments/jacobian_object1.yaml
    name: jacobian_object3
    collect: experiments/jacobian_teach_object3.yaml

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object3.yaml

jacobian_servo:
  ros__parameters:
    demonstration_file: demonstrations/object3.npz
