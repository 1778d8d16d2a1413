# Paper 001's conventional servo on object 2: the same law with one fixed Jacobian whose y
# column is fitted by least squares over the whole teach run (eq. 20 over its 1 mm motions,
# `tactile-servo fit-jacobian demonstrations/object2.npz --out config/jacobians/teach_object2.npz`;
# the teach run moves along y only, so z and roll come from the start region's probes).
experiment:
  ros__parameters:
    extends: experiments/jacobian_fixed_object2.yaml
    name: jacobian_lsq_object2
    controller: jacobian_lsq

jacobian_servo:
  ros__parameters:
    jacobian_file: jacobians/teach_object2.npz
