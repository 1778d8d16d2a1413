# Experiment bottle_ddmpc: the robust data-driven MPC (paper 000, section III, Algorithm 1)
# balances the bottle at c_ref = 0.13 m for 20 s with the default skin noise and the same three
# pushes as bottle_pid (same seed, same disturbances: the two are compared side by side by
# `tactile-servo compare`).
#   tactile-servo experiment config/experiments/bottle_ddmpc.yaml --out runs/ddmpc
# The data come from config/datasets/bottle_ddmpc.npz (made by bottle_ddmpc_collect.yaml); when
# that file is missing, the collection experiment runs first (into <out>/collect).
experiment:
  ros__parameters:
    extends: experiments/base/bottle_250hz.yaml
    name: bottle_ddmpc
    controller: ddmpc
    duration_s: 20.0
    seed: 1
    nodes: [bottle_sim, tactile_features, ddmpc_controller, forearm_ik, bag_recorder]
    simulator: bottle_sim
    analysis:
      module: bottle
      reference_param: ddmpc_controller.controller.reference_m
      settling_band_m: 0.005
    # a wall-clock budget would make lockstep results depend on machine load
    lockstep_sets: ["ddmpc_controller.controller.ddmpc.enforce_time_budget=false"]
    # real time: the solver's budget counts, and the IK halts on a stale tilt (sim time)
    realtime_sets: ["ddmpc_controller.controller.ddmpc.enforce_time_budget=true",
                    "forearm_ik.stale.timeout_s=0.05", "forearm_ik.use_sim_time=true"]
    # the dataset: made by this collection experiment when the file is missing
    collect: experiments/bottle_ddmpc_collect.yaml
    collect_param: ddmpc_controller.dataset_file

bottle_sim:
  ros__parameters:
    sim:
      world:
        bottle:
          initial_position_m: 0.13
        disturbance:
          times_s: [5.0, 10.0, 15.0]
          impulses_n_s: [0.03, -0.045, 0.02]

# The paper's structure (m = 1, p = 2, L = 50, N = 200, every frame at 250 Hz; n from the data).
# The paper gives no weights: they and the input limits were tuned at the shipped calibration
# point the same way as the PID (docs/calibration.md: bench calibration-map --retune 120
# --effort-weight 1; record: config/experiments/tuned/bottle_ddmpc_tuned.json), on the outputs
# normalised by the scales below and the input by input_scale_rad (0.01 rad, the default),
# with the input-increment cost r_input_change (beyond the paper; 0 is its cost).
ddmpc_controller:
  ros__parameters:
    dataset_file: datasets/bottle_ddmpc.npz
    controller:
      reference_m: 0.13
      sample_every: 1  # every frame (250 Hz), as the paper
      position_scale_m: 0.005
      velocity_scale_m_s: 0.03
      ddmpc:
        horizon: 50
        data_length: 200
        q_position: 1.0
        q_velocity: 0.510764
        r_input: 0.388554
        r_input_change: 1104.120582
        lambda_h: 32.586589
        lambda_sigma: 268559.468413
        u_max_rad: 0.056868
        du_max_rad: 0.003579  # per step: 0.89 rad/s at 250 Hz
        steps_per_solve: 1
        time_budget_s: 0.003
