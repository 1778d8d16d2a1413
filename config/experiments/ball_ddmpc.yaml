# Experiment ball_ddmpc: the robust data-driven MPC (paper 000, eq. 5-10, Algorithm 1) in two
# dimensions, beyond the paper: m = 2 inputs (the forearm's pitch and roll), p = 4 outputs (the
# contact along and across the skin and their velocities), L = 50 at 250 Hz. It balances a ball
# at (0.13 m, 0) for 20 s through the same three pushes as ball_pid (same seed, same scenario:
# `tactile-servo compare` puts them side by side).
#   tactile-servo experiment config/experiments/ball_ddmpc.yaml --out runs/ball_ddmpc
# The data come from config/datasets/ball_ddmpc.npz (made by ball_ddmpc_collect.yaml); when that
# file is missing, the collection experiment runs first (into <out>/collect).
experiment:
  ros__parameters:
    extends: experiments/base/ball_250hz.yaml
    name: ball_ddmpc
    controller: ddmpc
    duration_s: 20.0
    seed: 1
    nodes: [ball_sim, tactile_features, ball_ddmpc_controller, forearm_ik, bag_recorder]
    simulator: ball_sim
    analysis:
      module: ball
      reference_param: ball_ddmpc_controller.controller.reference_m
      reference_lateral_param: ball_ddmpc_controller.controller.reference_lateral_m
      settling_band_m: 0.005
    lockstep_sets: ["ball_ddmpc_controller.controller.ddmpc.enforce_time_budget=false"]
    realtime_sets: ["ball_ddmpc_controller.controller.ddmpc.enforce_time_budget=true",
                    "forearm_ik.stale.timeout_s=0.05", "forearm_ik.use_sim_time=true"]
    collect: experiments/ball_ddmpc_collect.yaml
    collect_param: ball_ddmpc_controller.dataset_file

ball_sim:
  ros__parameters:
    sim:
      world:
        ball:
          radius_m: 0.03
          mass_kg: 0.1
          initial_position_m: 0.13
          initial_lateral_m: 0.0
        disturbance:
          times_s: [5.0, 10.0, 15.0]
          impulses_x_n_s: [0.006, -0.004, 0.0]
          impulses_y_n_s: [0.0, 0.004, -0.006]

# The paper's structure with two inputs: L = 50, N = 200 (the newest 1.6 s of the collection:
# longer windows of these closed-loop data made every run fall, docs/ball.md), every frame at
# 250 Hz. The past window is n = 4 samples, not the dataset's 8 states: four outputs pin eight
# states in two samples, and with n = 8 the data at N = 200 are barely persistently exciting
# (132 Hankel rows, 135 columns) and the ball fell within 3.4 s. The weights and input limits
# are tuned like the PID's (tactile-servo tune ball_ddmpc --budget 240 --count 6 --from-file,
# from the bottle's tuned weights; record: config/experiments/tuned/ball_ddmpc_tuned.json).
ball_ddmpc_controller:
  ros__parameters:
    dataset_file: datasets/ball_ddmpc.npz
    controller:
      reference_m: 0.13
      reference_lateral_m: 0.0
      sample_every: 1
      order: 4
      position_scale_m: 0.005
      velocity_scale_m_s: 0.03
      ddmpc:
        horizon: 50
        data_length: 200
        q_position: 1.0
        q_velocity: 0.41611
        # tuned on the input in radians (the paper's cost as written): r_input 80 per rad^2
        input_scale_rad: 1.0
        r_input: 80.424781
        lambda_h: 1.532135
        lambda_sigma: 238.340545
        u_max_rad: 0.079471
        du_max_rad: 0.007986  # per step: 2.00 rad/s at 250 Hz
        steps_per_solve: 1
        time_budget_s: 0.003
