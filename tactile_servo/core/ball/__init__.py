"""Beyond paper 000: tactile servoing in two dimensions, a ball balanced on the forearm skin.

The paper's section V: "it can be extended to high-dimension servoing easily using the same
control theory if there are enough controllable degrees of freedom for the sensor". The
forearm's pitch moves the contact along the skin, its roll about its own axis moves it across.
The features are eq. (1)-(3) in two coordinates
(:class:`tactile_servo.core.bottle.feature_pipeline.FeaturePipeline` with ``dimensions = 2``),
the DDMPC is the paper's with m = 2 inputs and p = 4 outputs (:mod:`ddmpc_servo`, on
:class:`tactile_servo.core.bottle.ddmpc.Ddmpc`), the baseline one incremental PID per axis
(:mod:`pid`), and the IK takes both angles
(:class:`tactile_servo.core.bottle.forearm_ik.ForearmCommander`).
"""
