"""Paper 000, robust data-driven MPC for tactile servoing: a bottle balanced on a skinned forearm.

Features (eq. 1-3): :mod:`features`, :mod:`velocity`, :mod:`feature_pipeline`,
:mod:`dead_tactels`. Controllers behind :mod:`servo`: the incremental PID (:mod:`pid`) and the
DDMPC (eq. 5-10, Algorithm 1: :mod:`hankel`, :mod:`ddmpc`, :mod:`qp_solvers`,
:mod:`ddmpc_servo`, :mod:`system_order`, :mod:`excitation`). The arm: :mod:`forearm_ik`,
:mod:`trajectory`. Scoring: :mod:`metrics`.
"""
