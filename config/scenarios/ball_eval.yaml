# Evaluation scenarios of the ball experiments (two-dimensional servoing beyond paper 000): drawn
# like ball_train.yaml from another seed, with simulation seeds from 200000-299999, so no tuning
# run ever saw one of them (test_scenarios.py checks the sets are disjoint).
#   tactile-servo compare config/experiments/ball_ddmpc.yaml config/experiments/ball_pid.yaml --scenarios config/scenarios/ball_eval.yaml --count 50 --out runs/ball_eval
scenarios:
  name: ball_eval
  seed: 12
  sim_seeds: [200000, 299999]
  count: 200
  draws:
    # the ball: from a squash ball to a billiard ball's weight, 20-35 mm radius
    ball_sim.sim.world.ball.mass_kg: {uniform: [0.06, 0.15]}
    ball_sim.sim.world.ball.radius_m: {uniform: [0.02, 0.035]}
    ball_sim.sim.world.ball.lateral_friction: {uniform: [0.56, 1.04]}
    # where it is put down (the set point is 0.13 m along, 0 across)
    ball_sim.sim.world.ball.initial_position_m: {uniform: [0.12, 0.14]}
    ball_sim.sim.world.ball.initial_lateral_m: {uniform: [-0.01, 0.01]}
    # the skin's read-out noise and drift, from half to twice the nominal 25 / 60 counts
    ball_sim.sim.skin.readout.noise_counts: {uniform: [12.5, 50.0]}
    ball_sim.sim.skin.readout.drift_counts: {uniform: [30.0, 120.0]}
  pushes:
    # three pushes in different directions on the skin (spread round the circle), 4 s apart
    # at least, in the 20 s run
    param: ball_sim.sim.world.disturbance
    count: [3, 3]
    window_s: [3.0, 17.0]
    min_gap_s: 4.0
    impulse_n_s: [0.002, 0.006]
    directions: plane
