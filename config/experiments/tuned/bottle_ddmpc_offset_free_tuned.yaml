# bottle_ddmpc_offset_free_tuned: the tuned DDMPC with the moving equilibrium (beyond the paper:
# u^s follows the integral of the position error, ddmpc_controller.controller.equilibrium_gain;
# tactile_servo/core/ddmpc_servo.py), for the Fig. 9 comparison (docs/skin_noise.md). Not
# tuned itself: the gain and limit are those of bottle_ddmpc_trajectory_offset_free.yaml.
experiment:
  ros__parameters:
    extends: experiments/tuned/bottle_ddmpc_tuned.yaml
    name: bottle_ddmpc_offset_free_tuned
    controller: ddmpc_offset_free_tuned

ddmpc_controller:
  ros__parameters:
    controller:
      equilibrium_gain: 10.0
      equilibrium_limit_rad: 0.05
