"""What a user's input can get wrong, as every command reports it: a file, a parameter, a bag,
a node that refused its parameters, data that cannot serve a DDMPC (e.g. a collection that
lost the body in its window). ``tactile-servo`` reports these in one line with exit code 2;
anything else is a bug and keeps its traceback. No ROS."""
from __future__ import annotations

import yaml

from tactile_servo.core.bottle.ddmpc import DatasetError
from tactile_servo.core.config import ConfigError
from tactile_servo.core.errors import InputError
from tactile_servo.run.processes import NodeExitedError
from tactile_servo.spec.run_description import DescriptionError

__all__ = ["USER_ERRORS", "USER_ERROR_EXIT_CODE"]

USER_ERROR_EXIT_CODE = 2  # argparse's own for a bad command line
USER_ERRORS = (ConfigError, InputError, DescriptionError, NodeExitedError, OSError,
               yaml.YAMLError, DatasetError)
