# The conventional baseline on object 2: the same law with the initial Jacobian held fixed (no
# online update), as paper 001's Fig. 2 argues it works only near where it was taken.
experiment:
  ros__parameters:
    extends: experiments/jacobian_object2.yaml
    name: jacobian_fixed_object2
    controller: jacobian_fixed

jacobian_servo:
  ros__parameters:
    servo:
      update_jacobian: false
