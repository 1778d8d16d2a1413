"""Paper 001's world: the 3-DoF pad robot over an abacus-like object (:mod:`world`), the
40-barometer pad (:mod:`sensor`), both one frame at a time (:mod:`simulation`), and the
``pad_sim`` node (:mod:`node`)."""
