"""Paper 001, tactile servoing with a dynamic tactile Jacobian estimator: a pad following a taught
sequence of pressure images.

The Jacobian (initial estimate eq. 13-20, online update eq. 11-12): :mod:`tactile_jacobian`;
the PI servo (eq. 4) with step switching at NCC >= 0.9: :mod:`jacobian_servo`, :mod:`ncc`; the
teach run: :mod:`teach_motion`; the pad robot's IK: :mod:`pad_ik`.
"""
