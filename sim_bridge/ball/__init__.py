"""Beyond paper 000: a ball on the same skinned forearm, free to roll along and across it
(:mod:`world`), read out by the same skin emulator (:mod:`simulation`), and the ``ball_sim``
node (:mod:`node`)."""
