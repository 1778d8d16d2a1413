# The conventional baseline on object 3: the same law with the initial Jacobian held fixed.
experiment:
  ros__parameters:
    extends: experiments/jacobian_object3.yaml
    name: jacobian_fixed_object3
    controller: jacobian_fixed

jacobian_servo:
  ros__parameters:
    servo:
      update_jacobian: false
