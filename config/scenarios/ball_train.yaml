# Training scenarios of the ball experiments (two-dimensional servoing beyond paper 000; tactile-servo
# tune ball_pid / ball_ddmpc): what varies between runs, drawn from the set's seed. The
# simulation seeds come from 100000-199999, the evaluation set's from 200000-299999: the two
# sets share no scenario (test_scenarios.py checks it).
#   tactile-servo sweep config/experiments/ball_pid.yaml --scenarios config/scenarios/ball_train.yaml --count 20 --out runs/ball_sweep
scenarios:
  name: ball_train
  seed: 11
  sim_seeds: [100000, 199999]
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
