# Evaluation scenarios of the bottle experiments (tactile-servo sweep / tune): what varies between
# runs, drawn from the set's seed. Scenario k is drawn from SeedSequence([seed, k]), so it is the
# same on every machine and can be drawn alone. The set's simulation seeds (the sensor noise)
# come from 100000-199999; the evaluation set's from 200000-299999: the two sets share no
# scenario, by construction (test_scenarios.py checks it).
#   tactile-servo sweep config/experiments/bottle_pid.yaml --scenarios config/scenarios/bottle_eval.yaml --count 50 --out runs/sweep
scenarios:
  name: bottle_eval
  seed: 2
  sim_seeds: [200000, 299999]
  count: 200
  draws:
    # the bottle, +-30 % around the nominal 0.5 kg, 35 mm radius and friction 0.8
    bottle_sim.sim.world.bottle.mass_kg: {uniform: [0.35, 0.65]}
    bottle_sim.sim.world.bottle.radius_m: {uniform: [0.0245, 0.0455]}
    bottle_sim.sim.world.bottle.lateral_friction: {uniform: [0.56, 1.04]}
    # where it is put down (the set point is 0.13 m)
    bottle_sim.sim.world.bottle.initial_position_m: {uniform: [0.12, 0.14]}
    # the skin's read-out noise and drift, from half to twice the nominal 25 / 60 counts
    bottle_sim.sim.skin.readout.noise_counts: {uniform: [12.5, 50.0]}
    bottle_sim.sim.skin.readout.drift_counts: {uniform: [30.0, 120.0]}
    # the reference motion (paper 000, Fig. 9: forearm_ik.trajectory): none, half or the whole
    # Fig. 9 excursion of the elbow point (3 cm forward and up), at a period and start drawn
    forearm_ik.trajectory.amplitude_m: {choice: [[0.0, 0.0, 0.0], [0.015, 0.0, 0.015], [0.03, 0.0, 0.03]]}
    forearm_ik.trajectory.period_s: {uniform: [2.5, 6.0]}
    forearm_ik.trajectory.start_s: {uniform: [1.0, 4.0]}
  pushes:
    # one to three pushes of either sign, up to 0.045 N s (the largest of bottle_pid.yaml,
    # which the PID survives), at least 4 s apart, in the 20 s run
    param: bottle_sim.sim.world.disturbance
    count: [1, 3]
    window_s: [3.0, 17.0]
    min_gap_s: 4.0
    impulse_n_s: [0.01, 0.045]
