# Experiment bottle_pid: the paper's baseline (000, section IV): an incremental PID with a high
# derivative gain on the FIR velocity, saturation and a rate limit, tuned on the training
# scenarios, balancing the bottle at c_ref = 0.13 m on the forearm for 20 s on the shipped skin
# with oscillation (Fig. 7), through three pushes of different size and direction. Whether it
# keeps the bottle is a result, not a given: the claims report (tactile-servo reproduce) scores
# it over the evaluation seeds, and docs/calibration.md says where seed 1 loses it.
#   tactile-servo experiment config/experiments/bottle_pid.yaml --out runs/pid
# Each section below is a ROS 2 parameter file section of one node (see config/<node>.yaml for
# every parameter with its meaning); the experiment section is read by the runner only.
experiment:
  ros__parameters:
    extends: experiments/base/bottle_250hz.yaml
    name: bottle_pid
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

pid_controller:
  ros__parameters:
    pid:
      reference_m: 0.13
      # tuned at the shipped calibration point (docs/calibration.md): tactile-servo bench
      # calibration-map --retune 120 --effort-weight 1 (120 runs, 6 training scenarios, the
      # error and effort objective; record: config/experiments/tuned/bottle_pid_tuned.json)
      kp: 1.561487
      ki: 0.395419
      kd: 0.392141
      alpha_limit_rad: 0.23421
      alpha_rate_limit_rad_s: 0.513361
      derivative_input: velocity
