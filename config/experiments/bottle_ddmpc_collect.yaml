# Experiment bottle_ddmpc_collect: the DDMPC's data (paper 000, Algorithm 1 step 1).
# The tuned PID keeps the bottle on the forearm at the DDMPC's control rate (150 Hz: every 2nd
# feature sample) while a ramped PRBS (+-5 mrad, switching every 0.2 s) is added to its command,
# so the input is persistently exciting; two pushes take the bottle far from the equilibrium.
# Seed 101 is a training seed (the evaluation seeds 1-5 are never used for data or tuning).
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect.yaml --out runs/collect
# writes runs/collect/dataset.npz (cut from runs/collect/bag as the experiment.dataset section
# says); config/datasets/bottle_ddmpc.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/base/bottle_250hz.yaml
    name: bottle_ddmpc_collect
    controller: pid
    duration_s: 12.0
    seed: 101
    nodes: [bottle_sim, tactile_features, pid_controller, forearm_ik, bag_recorder]
    simulator: bottle_sim
    analysis:
      module: bottle
      reference_param: pid_controller.pid.reference_m
      settling_band_m: 0.005
    dataset:
      enabled: true
      sample_every: 1
      order: 0  # n from the data: the Hankel singular values (core/system_order.py)
      outputs: 2
      reference_m: 0.13
      start_s: 1.0
      horizon: 50

bottle_sim:
  ros__parameters:
    sim:
      world:
        bottle:
          initial_position_m: 0.13
        disturbance:
          times_s: [5.0, 10.0]
          impulses_n_s: [0.03, -0.045]

tactile_features:
  ros__parameters:
    velocity:
      kind: fir
      fir_order: 31
      fir_cutoff_hz: 10.0

pid_controller:
  ros__parameters:
    pid:
      reference_m: 0.13
      kp: 4.0
      ki: 3.0
      kd: 0.6
    excitation:
      amplitude_rad: 0.005
      hold_s: 0.2
      rate_limit_rad_s: 0.6
      seed: 7
