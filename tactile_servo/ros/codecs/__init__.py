"""Every message codec of the project, one writer and one reader per message kind: the nodes, the
analysis, the replay and the tools build and read messages only through here.

One module per family: :mod:`~tactile_servo.ros.codecs.common` (stamps, images, layouts, joint
states, statuses), :mod:`~tactile_servo.ros.codecs.bottle` (paper 000),
:mod:`~tactile_servo.ros.codecs.pad` (paper 001), :mod:`~tactile_servo.ros.codecs.scene` (the
live view). The topics they go on: :mod:`tactile_servo.ros.topics`.
"""
from tactile_servo.ros.codecs.bottle import *  # noqa: F401,F403
from tactile_servo.ros.codecs.bottle import __all__ as _bottle
from tactile_servo.ros.codecs.common import *  # noqa: F401,F403
from tactile_servo.ros.codecs.common import __all__ as _common
from tactile_servo.ros.codecs.pad import *  # noqa: F401,F403
from tactile_servo.ros.codecs.pad import __all__ as _pad
from tactile_servo.ros.codecs.scene import *  # noqa: F401,F403
from tactile_servo.ros.codecs.scene import __all__ as _scene

__all__ = [*_common, *_bottle, *_pad, *_scene]
