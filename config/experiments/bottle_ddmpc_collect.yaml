# Experiment bottle_ddmpc_collect: the DDMPC's data (paper 000, Algorithm 1 step 1).
# A PID keeps the bottle on the forearm at the DDMPC's control rate (250 Hz: every frame) while a
# ramped PRBS (+-5 mrad, switching every 0.2 s) is added to its command, so the input is
# persistently exciting. Under the noisy skin (issue 12) the PID loses the bottle after about
# 5 s, so the data are cut from 1 to 5 s (1000 samples; the paper used N = 200), before the
# first push; the system order n is chosen from the data (the Hankel singular values).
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
      end_s: 5.0  # before the first push: under the noisy skin the PID keeps the bottle
                  # only so long (it fell at 5.6 s on this seed)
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
      fir_cutoff_hz: 15.4  # the collection PID's

pid_controller:
  ros__parameters:
    # the best of a 72-run search on the noisy skin (tactile-servo tune pid --budget 72 --count 3,
    # issue 12): no PID keeps the bottle for long on it, this one until about 5 s here
    pid:
      reference_m: 0.13
      kp: 4.09
      ki: 2.99
      kd: 0.556
    excitation:
      amplitude_rad: 0.005
      hold_s: 0.2
      rate_limit_rad_s: 0.6
      seed: 7
