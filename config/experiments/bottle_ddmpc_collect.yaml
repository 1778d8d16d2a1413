# Experiment bottle_ddmpc_collect: the DDMPC's data (paper 000, Algorithm 1 step 1: "we collected
# the past data ... under a fine-tuning incremental PID controller"). A PID (its gains below, the
# velocity filter of every bottle experiment) keeps the bottle at the DDMPC's control rate
# (250 Hz: every frame) while a ramped PRBS switching every 0.2 s is added to its command, so that
# the input is persistently exciting; the data are cut from 1 to 5 s, before the first push, and
# the system order n is chosen from them (the Hankel singular values).
# The gains are this file's own (tuned on a gentler skin, docs/calibration.md "The DDMPC's
# data"), not bottle_pid.yaml's: re-tuning the baseline must not change the DDMPC's data. The
# PRBS amplitude is large enough that the data are not the skin's noise alone.
# The data are mostly this PID's law: at the shipped skin its law explains 92 % of the input
# increments (the dataset's recorded quality; docs/ddmpc_data.md has the designs tried to show
# the plant instead, none of which gave a DDMPC that balances).
# Seed 101 is a training seed (the evaluation seeds 1-5 are never used for data or tuning).
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect.yaml --out runs/collect
# writes runs/collect/dataset.npz (cut from the run as the experiment.dataset section says);
# config/datasets/bottle_ddmpc.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/bottle_pid.yaml
    name: bottle_ddmpc_collect
    duration_s: 12.0
    seed: 101
    dataset:
      enabled: true
      sample_every: 1
      order: 0  # n from the data: the Hankel singular values (core/bottle/system_order.py)
      outputs: 2
      reference_m: 0.13
      start_s: 1.0
      end_s: 5.0  # the DDMPC uses the newest N = 200 (0.8 s) of them
      horizon: 50

bottle_sim:
  ros__parameters:
    sim:
      world:
        disturbance:
          times_s: [5.0, 10.0]
          impulses_n_s: [0.03, -0.045]

pid_controller:
  ros__parameters:
    pid:
      kp: 1.670042
      ki: 0.041305
      kd: 0.622663
      alpha_limit_rad: 0.126665
      alpha_rate_limit_rad_s: 2.0
      derivative_input: velocity
    excitation:
      amplitude_rad: 0.015
      hold_s: 0.2
      rate_limit_rad_s: 0.6
      seed: 7
