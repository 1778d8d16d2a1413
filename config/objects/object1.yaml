# Abacus-like object 1 (paper 001, Fig. 4): a bar with a row of beads along y, 10 mm apart.
# The first three beads are the starting region it shares with object 2 (the initial Jacobian is
# taken there and reused for both). Each list has one entry per bump.
object:
  ros__parameters:
    name: object1
    body_length_m: 0.25
    body_width_m: 0.03
    body_height_m: 0.02
    body_start_y_m: -0.03
    kinds:         [sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere]
    positions_y_m: [0.000,  0.010,  0.020,  0.030,  0.040,  0.050,  0.060,  0.070,  0.080,  0.090,  0.100,  0.110,  0.120,  0.130,  0.140,  0.150,  0.160,  0.170,  0.180,  0.190]
    sizes_m:       [0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004]
    heights_m:     [0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003,  0.003]
    friction: 0.3
