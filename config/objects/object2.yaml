# Abacus-like object 2 (paper 001, Fig. 4): the same starting region as object 1 (three beads at
# 0, 10, 20 mm, 3 mm high), then another pattern: discs lying across the bar (cylinders) at
# uneven spacing and heights, with low ridges (boxes) between some of them. Each list has one
# entry per bump; a disc's top sticks out heights_m above the bar.
object:
  ros__parameters:
    name: object2
    body_length_m: 0.25
    body_width_m: 0.03
    body_height_m: 0.02
    body_start_y_m: -0.03
    kinds:         [sphere, sphere, sphere, cylinder, box,    cylinder, cylinder, box,    cylinder, cylinder, box,    cylinder, cylinder, cylinder, box,    cylinder]
    positions_y_m: [0.000,  0.010,  0.020,  0.034,    0.0405, 0.047,    0.058,    0.066,  0.074,    0.087,    0.094,  0.101,    0.112,    0.124,    0.131,  0.138]
    sizes_m:       [0.004,  0.004,  0.004,  0.004,    0.0015, 0.004,    0.004,    0.0015, 0.004,    0.004,    0.0015, 0.004,    0.004,    0.004,    0.0015, 0.004]
    heights_m:     [0.003,  0.003,  0.003,  0.0025,   0.001,  0.003,    0.002,    0.001,  0.0035,   0.0025,   0.001,  0.003,    0.002,    0.0035,   0.001,  0.0025]
    friction: 0.3
