"""Paper 000's world: the 7-DoF arm with its skinned forearm and a bottle rolling on it
(:mod:`arm_world`), the 706-tactel skin read row by row (:mod:`skin`), both one frame at a
time (:mod:`simulation`), and the ``bottle_sim`` node (:mod:`node`)."""
