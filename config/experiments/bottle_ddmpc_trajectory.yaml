# Experiment bottle_ddmpc_trajectory: the robustness test of paper 000, Fig. 9. As bottle_ddmpc, and
# the forearm follows a reference trajectory while balancing: its elbow point moves 4.2 cm
# forward and up (3 cm each: along the arc about the shoulder, the one direction the arm can
# carry a level forearm in) and back every 2.5 s from t = 2 s (forearm_ik.trajectory), forearm
# level, the controller's tilt on top; the three pushes as in bottle_ddmpc.
#   tactile-servo compare config/experiments/bottle_pid_trajectory.yaml \
#       config/experiments/bottle_ddmpc_trajectory.yaml --seeds 1,2,3 --out runs/fig9
experiment:
  ros__parameters:
    extends: experiments/base/bottle_250hz.yaml
    name: bottle_ddmpc_trajectory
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

tactile_features:
  ros__parameters:
    velocity:
      kind: fir
      fir_order: 31
      fir_cutoff_hz: 10.0

# Deviations from the paper's defaults (m = 1, p = 2, L = 50, N = 200 kept): 150 Hz instead of
# 250 Hz, normalised outputs, lambda_h = 1000; see README "DDMPC" for the numbers behind each.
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
        q_velocity: 0.1
        r_input: 10.0
        lambda_h: 1000.0
        lambda_sigma: 1000.0
        u_max_rad: 0.25
        du_max_rad: 0.008  # per step: 2 rad/s at 250 Hz
        steps_per_solve: 1
        time_budget_s: 0.003

forearm_ik:
  ros__parameters:
    trajectory:
      amplitude_m: [0.03, 0.0, 0.03]
      period_s: 2.5
      start_s: 2.0
