# The probe pass along object 3's taught path (beyond paper 001): the teach motion at a fifth of
# its speed, 2 mm/s, with sine waves of z (0.2 mm, 3.1 Hz) and roll (20 mrad, 4.7 Hz) riding on
# it, so that every millimetre of the path shows how the image changes along each DoF. Not a
# demonstration (its images carry the dithers): `tactile-servo fit-jacobian --window-m` fits
# a Jacobian per window of it, the servo's prior along the path
# (config/jacobians/path_object3.npz; docs/jacobian_servo.md):
#   tactile-servo experiment config/experiments/jacobian_probe_path_object3.yaml --out runs/path3 --driver in-process
#   tactile-servo fit-jacobian runs/path3/demonstration.npz --window-m 0.001 --out config/jacobians/path_object3.npz
experiment:
  ros__parameters:
    extends: experiments/jacobian_teach_object3.yaml
    name: jacobian_probe_path_object3
    duration_s: 57.5

pad_teacher:
  ros__parameters:
    motion:
      length_m: 0.110
      speed_m_s: 0.002
      dither: [0.0, 0.0002, 0.02]
      dither_hz: [1.0, 3.1, 4.7]
