# Abacus-like object 1 (paper 001, Fig. 4): a bar with a row of beads along y. The first three
# beads (0, 10, 20 mm, 3 mm high) are the starting region it shares with object 2: the initial
# Jacobian is taken there and reused for both. After it the spacing (8-13 mm) and the heights
# (2-3.5 mm) vary, so that no two places along the bar press the same image into the pad (with
# evenly spaced equal beads every image repeats one spacing on, and the step switching cannot
# tell where the pad is). Each list has one entry per bump; a bead is a sphere whose top sticks
# out heights_m above the bar.
object:
  ros__parameters:
    name: object1
    body_length_m: 0.25
    body_width_m: 0.03
    body_height_m: 0.02
    body_start_y_m: -0.03
    kinds:         [sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere, sphere]
    positions_y_m: [0.000,  0.010,  0.020,  0.029,  0.041,  0.050,  0.063,  0.071,  0.084,  0.096,  0.104,  0.117,  0.126,  0.139,  0.151,  0.160,  0.172,  0.181,  0.193]
    sizes_m:       [0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004,  0.004]
    heights_m:     [0.003,  0.003,  0.003,  0.002,  0.0035, 0.0025, 0.003,  0.002,  0.0035, 0.003,  0.0025, 0.002,  0.0035, 0.003,  0.002,  0.0035, 0.0025, 0.003,  0.002]
    friction: 0.3
