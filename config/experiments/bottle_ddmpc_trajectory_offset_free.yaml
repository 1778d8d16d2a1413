# Experiment bottle_ddmpc_trajectory_offset_free: Fig. 9's trajectory with the offset-free DDMPC
# (beyond the paper: the incremental input, ddmpc_controller.controller.input_form; see
# tactile_servo/core/ddmpc_servo.py). The forearm's motion is a persistent forcing that the
# paper's formulation answers with a steady position error; the incremental form holds the tilt
# that cancels it.
#   tactile-servo compare config/experiments/bottle_ddmpc_trajectory.yaml \
#       config/experiments/bottle_ddmpc_trajectory_offset_free.yaml --seeds 1,2,3 --out runs/fig9_offset
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_trajectory.yaml
    name: bottle_ddmpc_trajectory_offset_free
    controller: ddmpc_offset_free

ddmpc_controller:
  ros__parameters:
    controller:
      input_form: incremental
      ddmpc:
        # the incremental form's predictions shrink towards zero under a heavy lambda_h (the
        # linear stand-in drifted at 1000): test_ddmpc_servo.py
        lambda_h: 100.0
        q_velocity: 1.0
