# Experiment bottle_ddmpc_collect_open_loop: DDMPC data without a collector in them (paper 000,
# section IV: "the data can be collected without using any control policy"). The bottle starts
# at rest at c_ref on the level forearm; from 0.1 s to 1.1 s the command is a ramped PRBS alone
# (30 mrad, switching every 0.1 s, 5 rad/s ramps), the PID's feedback off
# (pid_controller.servo.open_loop_*; it takes over early if the bottle strays 80 mm); the data
# are that second (N = 200 of its 250 samples are used). The bottle rolls tens of mm in it and
# stays on the skin; the PID catches it afterwards or not (the run's metrics are not the point).
# Measured at the skin of s = 1 (docs/ddmpc_data.md): the collector's law explains 1 % of the
# input increments, the input Hankel matrix has full rank; but the DDMPC on these data cannot
# balance (tuned with 120 runs: a fall in at least one of six training scenarios at every
# point), and its data predict a 5 mrad step wrong by 10x the plant's RMS response: the skin's
# creep makes the measured position lag the true one by several mm in the open-loop rolls.
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_open_loop.yaml --driver in-process --out runs/collect_open
#   tactile-servo ddmpc-law --set ddmpc_controller.dataset_file=runs/collect_open/dataset.npz
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect.yaml
    name: bottle_ddmpc_collect_open_loop
    duration_s: 2.0
    dataset:
      start_s: 0.1
      end_s: 1.1

pid_controller:
  ros__parameters:
    servo:
      open_loop_start_s: 0.1
      open_loop_duration_s: 1.0
      open_loop_abort_m: 0.08
    excitation:
      amplitude_rad: 0.03
      hold_s: 0.1
      rate_limit_rad_s: 5.0
