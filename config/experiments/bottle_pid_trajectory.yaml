# Experiment bottle_pid_trajectory: the robustness test of paper 000, Fig. 9. As bottle_pid, and
# the forearm follows a reference trajectory while balancing: its elbow point moves 4.2 cm
# forward and up (3 cm each: along the arc about the shoulder, the one direction the arm can
# carry a level forearm in) and back every 2.5 s from t = 2 s (forearm_ik.trajectory), forearm
# level, the controller's tilt on top; the three pushes as in bottle_pid.
#   tactile-servo compare config/experiments/bottle_pid_trajectory.yaml \
#       config/experiments/bottle_ddmpc_trajectory.yaml --seeds 1,2,3 --out runs/fig9
experiment:
  ros__parameters:
    extends: experiments/base/bottle_250hz.yaml
    name: bottle_pid_trajectory
    controller: pid
    duration_s: 20.0
    seed: 1
    nodes: [bottle_sim, tactile_features, pid_controller, forearm_ik, bag_recorder]
    simulator: bottle_sim
    # real time: the IK halts on a stale tilt (judged on sim time)
    realtime_sets: ["forearm_ik.stale.timeout_s=0.05", "forearm_ik.use_sim_time=true"]
    analysis:
      module: bottle
      reference_param: pid_controller.pid.reference_m
      settling_band_m: 0.005

bottle_sim:
  ros__parameters:
    sim:
      world:
        bottle:
          initial_position_m: 0.13
        disturbance:
          times_s: [5.0, 10.0, 15.0]
          impulses_n_s: [0.03, -0.045, 0.02]

# Gains and velocity filter: the best of a two-stage grid search on training seeds 101-103
# (never the evaluation seeds 1-5; records in experiments/tuning/), see docs/bottle.md "PID baseline".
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

forearm_ik:
  ros__parameters:
    trajectory:
      amplitude_m: [0.03, 0.0, 0.03]
      period_s: 2.5
      start_s: 2.0
