# Experiment bottle_ddmpc_sensor_faults: bottle_ddmpc with every fault the simulator injects, one
# after the other, between and after the pushes (5, 10, 15 s), and the DDMPC's solver failing:
#   6.0 s  the skin stops for 100 ms          -> the controller resets its history (input gap)
#   7.0 s  a 200 ms burst of read-out noise   -> the strongest region still wins; noisy frames counted
#  11.0 s  the 6 most loaded tactels die      -> the features find them and read them from their
#                                              neighbours (dead_tactels_found)
#  13.0 s  the solver fails for 200 ms        -> the rest of the last plan, then rest at the rate limit
#  17.0 s  the bottle is lifted off for 0.5 s -> no contact: the tilt returns to rest; put back: resumes
#   tactile-servo experiment config/experiments/faults/bottle_ddmpc_sensor_faults.yaml --out runs/f
# What each node did is on /diagnostics (in the bag); docs/faults.md has the measured outcome.
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_sensor_faults

bottle_sim:
  ros__parameters:
    sim:
      faults:
        skin_pause_at_s: [6.0]
        skin_pause_s: 0.1
        noise_burst_at_s: [7.0]
        noise_burst_s: 0.2
        noise_burst_counts: 250.0
        tactels_die_at_s: [11.0]
        tactels_die_count: 6
        lift_at_s: [17.0]
        lift_s: 0.5
        lift_height_m: 0.03

ddmpc_controller:
  ros__parameters:
    controller:
      solver_faults:
        at_s: [13.0]
        duration_s: 0.2
        kind: failure
