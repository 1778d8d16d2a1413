# Experiment bottle_ddmpc_collect_excited: DDMPC data in closed loop where the excitation, not
# the collector, makes most of the input's changes: the collecting PID at 0.6 of
# bottle_ddmpc_collect.yaml's gains, a PRBS of 30 mrad switching every 50 ms (2 rad/s ramps),
# the data cut from 1 to 5 s as there.
# Measured at the skin of s = 1 (docs/ddmpc_data.md): the collector's law explains 36 % of the
# input increments (95 % in bottle_ddmpc_collect.yaml's data), and its data predict a 5 mrad
# step wrong by 10x (position) and 19x (velocity) the plant's RMS response; a near design (share
# 40 %) gave a DDMPC that kept the bottle in none of its 120-run tuning's points.
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_excited.yaml --driver in-process --out runs/collect_excited
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect.yaml
    name: bottle_ddmpc_collect_excited

pid_controller:
  ros__parameters:
    pid:
      kp: 1.002025
      ki: 0.024783
      kd: 0.373598
      alpha_limit_rad: 0.2
    excitation:
      amplitude_rad: 0.03
      hold_s: 0.05
      rate_limit_rad_s: 2.0
