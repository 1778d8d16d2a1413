# Experiment bottle_ddmpc_trajectory_offset_free: Fig. 9's trajectory with an offset-free DDMPC
# (beyond the paper): the equilibrium input u^s of the paper's formulation follows the integral
# of the position error (ddmpc_controller.controller.equilibrium_gain; see
# tactile_servo/core/bottle/ddmpc_servo.py), so a persistent forcing by the forearm's motion moves the
# equilibrium instead of leaving a steady position error. (The incremental input form drops the
# bottle on the noisy skin: docs/skin_noise.md.)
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
      equilibrium_gain: 10.0
      equilibrium_limit_rad: 0.05
