# Abacus-like object 2 (paper 001, Fig. 4): the same starting region as object 1 (three beads,
# 10 mm apart), then a different pattern: discs lying across the bar, 14 mm apart, of alternating
# heights, with a low ridge in between. Each list has one entry per bump.
object:
  ros__parameters:
    name: object2
    body_length_m: 0.25
    body_width_m: 0.03
    body_height_m: 0.02
    body_start_y_m: -0.03
    kinds:         [sphere, sphere, sphere, cylinder, box,    cylinder, box,    cylinder, box,    cylinder, box,    cylinder, box,    cylinder, box,    cylinder]
    positions_y_m: [0.000,  0.010,  0.020,  0.034,    0.041,  0.048,    0.055,  0.062,    0.069,  0.076,    0.083,  0.090,    0.097,  0.104,    0.111,  0.118]
    sizes_m:       [0.004,  0.004,  0.004,  0.004,    0.0015, 0.004,    0.0015, 0.004,    0.0015, 0.004,    0.0015, 0.004,    0.0015, 0.004,    0.0015, 0.004]
    heights_m:     [0.003,  0.003,  0.003,  0.003,    0.001,  0.002,    0.001,  0.003,    0.001,  0.002,    0.001,  0.003,    0.001,  0.002,    0.001,  0.003]
    friction: 0.3
