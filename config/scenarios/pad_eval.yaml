# Evaluation scenarios of paper 001's servo (tactile-servo compare --scenarios), on every
# object (object 3 included: the tuning never saw it): what varies between runs, drawn from the
# set's seed as for the bottle (config/scenarios/bottle_eval.yaml). Simulation seeds (the pad's
# read-out noise) from 400000-499999; the training set's from 300000-399999: the two sets share
# no scenario.
#   tactile-servo compare config/experiments/jacobian_object1.yaml config/experiments/jacobian_object2.yaml \
#       config/experiments/jacobian_object3.yaml --scenarios config/scenarios/pad_eval.yaml --count 10 --out runs/pad_eval
scenarios:
  name: pad_eval
  seed: 12
  sim_seeds: [400000, 499999]
  count: 100
  draws:
    # where the pad starts: up to 5 mm beside the taught start along y, 0.5 mm deeper or
    # shallower than the taught depth (joint z -8 mm), up to 20 mrad of roll
    pad_sim.sim.world.initial_pose: {uniform: [[-0.005, -0.0085, -0.02], [0.005, -0.0075, 0.02]]}
    # the barometers' read-out, from half to twice the nominal offset, drift and noise
    pad_sim.sim.pad.readout.offset_std_kpa: {uniform: [0.1, 0.4]}
    pad_sim.sim.pad.readout.drift_std_kpa: {uniform: [0.025, 0.1]}
    pad_sim.sim.pad.readout.noise_kpa: {uniform: [0.01, 0.04]}
