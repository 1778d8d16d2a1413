# Experiment jacobian_object1_shift: paper 001's servo on object 1 while someone knocks the
# object: at 8 s it slides 2 mm along +y (at 20 mm/s). The pad's image moves with the object,
# its own travel does not, so the travel gate refuses the steps where they now are; the step
# times out, the servo retreats along the taught path, scans for the step's image around where
# its travel put it, finds it 2 mm on and takes the travel's origin anew there (docs/faults.md,
# docs/jacobian_servo.md). The slide's start and end are on /diagnostics (pad_sim).
#   tactile-servo experiment config/experiments/faults/jacobian_object1_shift.yaml --out runs/shift
#   tactile-servo compare config/experiments/faults/jacobian_object1_shift.yaml --scenarios config/scenarios/pad_eval.yaml --count 10 --out runs/shift_eval
experiment:
  ros__parameters:
    extends: experiments/jacobian_object1.yaml
    name: jacobian_object1_shift

pad_sim:
  ros__parameters:
    sim:
      faults:
        object_shift_at_s: [8.0]
        object_shift_m: 0.002
        object_shift_speed_m_s: 0.02
