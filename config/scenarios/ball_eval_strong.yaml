# Evaluation scenarios with stronger pushes (0.006-0.012 N s: up to twice ball_eval.yaml's), to map where
# the two controllers part: drawn like ball_eval.yaml from another seed, with simulation seeds
# from the evaluation range (no tuning run saw any of them).
#   tactile-servo compare config/experiments/ball_ddmpc.yaml config/experiments/ball_pid.yaml --scenarios config/scenarios/ball_eval_strong.yaml --count 20 --out runs/ball_strong
scenarios:
  name: ball_eval_strong
  seed: 13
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
    impulse_n_s: [0.006, 0.012]
    directions: plane
