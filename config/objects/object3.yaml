# Abacus-like object 3 (beyond the paper's two; kept out of every tuning run): the starting
# region of objects 1 and 2 (three beads at 0, 10, 20 mm, 4 mm radius, 3 mm high), then beads of
# one height (3 mm) whose radii vary from 2.5 to 6 mm at spacings of 9-12 mm. Only the beads'
# sizes tell these places apart: a pad that felt bead positions alone would see an almost
# periodic pattern; the contact patches of the pad model (sim_bridge/pad/sensor.py) make them
# differ. Each list has one entry per bump; a bead's top sticks out heights_m above the bar.
object:
  ros__parameters:
    name: object3
    body_length_m: 0.25
    body_width_m: 0.03
    body_height_m: 0.02
    body_start_y_m: -0.03
    kinds:         [sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere]
    positions_y_m: [0.000,  0.010,  0.020,  0.031,  0.041,  0.051,  0.063,  0.072,  0.084,  0.094,  0.106,  0.116,  0.127]
    sizes_m:       [0.004,  0.004,  0.004,  0.006,  0.0025, 0.005,  0.003,  0.006,  0.0025, 0.0045, 0.006,  0.003,  0.005]
    heights_m:     [0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003]
    friction: 0.3
