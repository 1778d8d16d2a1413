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
      # tuned on the training scenarios (tactile-servo tune ball_pid --budget 240 --count 6
      # --from-file, from the bottle's collection gains on both axes, kp 1.67, ki 0.041, kd
      # 0.62, limit 0.127 rad, rate 2 rad/s; record: config/experiments/tuned/ball_pid_tuned.json)
      along:
        kp: 1.474675
        ki: 0.900083
        kd: 0.523008
        limit_rad: 0.072464
        rate_limit_rad_s: 1.924241
      across:
        kp: 1.474675
        ki: 0.900083
        kd: 0.523008
        limit_rad: 0.072464
        rate_limit_rad_s: 1.924241
