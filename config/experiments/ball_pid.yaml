# Experiment ball_pid: the two-dimensional baseline. One incremental PID per axis (paper 000's
# baseline, core/ball/pid.py) balances a ball at (0.13 m along, 0 across) on the forearm skin for
# 20 s through three pushes in different directions: the forearm's pitch answers the error along
# the skin, its roll the error across.
#   tactile-servo experiment config/experiments/ball_pid.yaml --out runs/ball_pid
experiment:
  ros__parameters:
    extends: experiments/base/ball_250hz.yaml
    name: ball_pid
    controller: pid
    duration_s: 20.0
    seed: 1
    nodes: [ball_sim, tactile_features, ball_pid_controller, forearm_ik, bag_recorder]
    simulator: ball_sim
    realtime_sets: ["forearm_ik.stale.timeout_s=0.05", "forearm_ik.use_sim_time=true"]
    analysis:
      module: ball
      reference_param: ball_pid_controller.pid.reference_m
      reference_lateral_param: ball_pid_controller.pid.reference_lateral_m
      settling_band_m: 0.005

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

ball_pid_controller:
  ros__parameters:
    pid:
      reference_m: 0.13
      reference_lateral_m: 0.0
      along:
        kp: 3.674193
        ki: 1.352203
        kd: 0.691532
        limit_rad: 0.216464
        rate_limit_rad_s: 0.478352
      across:
        kp: 3.674193
        ki: 1.352203
        kd: 0.691532
        limit_rad: 0.216464
        rate_limit_rad_s: 0.478352
