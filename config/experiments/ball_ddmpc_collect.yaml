# Experiment ball_ddmpc_collect: the two-input DDMPC's data (paper 000's Algorithm 1 step 1 on
# both axes). The two-axis PID (its gains below) keeps the ball at the DDMPC's control rate (250
# Hz: every frame) while a ramped PRBS switching every 0.2 s is added to each command, with its
# own seed per axis, so that both inputs are persistently exciting and not correlated; the data
# are cut from 1 to 16 s (no push in this run; the ball fell at 19 s) and the system order n is
# chosen from them (the Hankel singular values, at least one state per output).
# The gains are this file's own (the bottle's collection gains, bottle_ddmpc_collect.yaml, on both
# axes), so that re-tuning the baseline does not change the DDMPC's data: with the bottle's tuned
# PID and the PRBS (rigid contact, the bottle's contact thresholds) the loop lost the ball within
# 2.6 s and oscillated with growing amplitude even on a noise-free skin. The PRBS is 0.01 rad
# (0.015, the bottle's, lost the ball within 2.6-5 s); the data are long (15 s) because their
# signal is small against the skin's noise.
# Seed 101 is a training seed.
#   tactile-servo experiment config/experiments/ball_ddmpc_collect.yaml --out runs/ball_collect
# writes runs/ball_collect/dataset.npz; config/datasets/ball_ddmpc.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/ball_pid.yaml
    name: ball_ddmpc_collect
    duration_s: 17.0
    seed: 101
    dataset:
      enabled: true
      sample_every: 1
      order: 0
      inputs: 2
      outputs: 4
      reference_m: 0.13
      reference_lateral_m: 0.0
      start_s: 1.0
      end_s: 16.0
      horizon: 50

ball_sim:
  ros__parameters:
    sim:
      world:
        disturbance:
          times_s: []
          impulses_x_n_s: []
          impulses_y_n_s: []

ball_pid_controller:
  ros__parameters:
    pid:
      along: &collection_gains  # the bottle's collection gains (bottle_ddmpc_collect.yaml)
        kp: 1.670042
        ki: 0.041305
        kd: 0.622663
        limit_rad: 0.126665
        rate_limit_rad_s: 2.0
      across: *collection_gains
      excitation_along:
        amplitude_rad: 0.01
        hold_s: 0.2
        rate_limit_rad_s: 0.6
        seed: 7
      excitation_across:
        amplitude_rad: 0.01
        hold_s: 0.2
        rate_limit_rad_s: 0.6
        seed: 8
