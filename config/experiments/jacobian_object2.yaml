# Paper 001 on object 2: the same servo and the same initial Jacobian (taken on the starting
# region both objects share) on the second pattern.
experiment:
  ros__parameters:
    extends: experiments/jacobian_object1.yaml
    name: jacobian_object2
    collect: experiments/jacobian_teach_object2.yaml

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object2.yaml

jacobian_servo:
  ros__parameters:
    demonstration_file: demonstrations/object2.npz
