"""Every topic of the graph and every status name on ``/diagnostics``, in one place (no ROS import,
so that the in-process driver and the analysis can name them too).

Names are relative, as the nodes create them (a namespace or a remap moves them); a bag records
them absolute (:func:`absolute`). Each topic's message type and fields are documented with its
codec (:mod:`tactile_servo.ros.codecs`) and its node.
"""
from __future__ import annotations

__all__ = ["absolute", "SKIN_FRAME", "SKIN_LAYOUT", "JOINT_STATES", "JOINT_COMMANDS",
           "CONTACT_TRUTH", "BOTTLE_IMPULSE", "FEATURES", "CONTACT_INFO", "TILT", "DDMPC_STATUS",
           "PREDICTED_CONTACT", "PLANNED_TILT", "FOREARM_REFERENCE", "PAD_IMAGE", "PAD_LAYOUT",
           "PAD_CONTACT", "PAD_TWIST", "JACOBIAN_STATUS", "ROBOT_DESCRIPTION", "TF", "TF_STATIC",
           "PRESSURE_CLOUD", "SCENE_MARKERS", "SCENE_OBJECT", "CLOCK", "DIAGNOSTICS",
           "DESCRIPTION", "ROSOUT", "PARAMETER_EVENTS", "LOOP_SUFFIX", "FAULTS_SUFFIX",
           "STATE_SUFFIX", "RUNNER_FAULTS", "RUNNER", "PAUSE_SERVICE", "RESET_SERVICE",
           "REARM_SERVICE"]

# paper 000: the bottle on the forearm
SKIN_FRAME = "skin/frame"  # the pressure frame (simulator -> features)
SKIN_LAYOUT = "skin/layout"  # the tactel layout, latched
JOINT_STATES = "joint_states"  # measured joints (both simulators)
JOINT_COMMANDS = "joint_commands"  # position commands (both IKs -> their simulator)
CONTACT_TRUTH = "sim/contact_truth"  # the bottle's ground truth, for evaluation only
BOTTLE_IMPULSE = "sim/bottle_impulse"  # a push on the bottle
FEATURES = "tactile/features"  # y = [c, c_dot] (features -> controller)
CONTACT_INFO = "tactile/contact_info"  # force, area, tactels of the contact
TILT = "controller/forearm_tilt"  # the tilt command (controller -> IK)
DDMPC_STATUS = "controller/ddmpc_status"  # the DDMPC's step at each control instant
PREDICTED_CONTACT = "controller/predicted_contact"  # the DDMPC's predicted contact position
PLANNED_TILT = "controller/planned_tilt"  # the DDMPC's planned inputs
FOREARM_REFERENCE = "forearm/reference"  # an explicit target for the elbow point (IK)

# paper 001: the pad
PAD_IMAGE = "pad/image"  # the pad's pressure image (simulator -> servo)
PAD_LAYOUT = "pad/layout"  # the barometers' layout, latched
PAD_CONTACT = "sim/pad_contact"  # the total contact force, for evaluation only
PAD_TWIST = "pad/cmd_twist"  # the pad velocity (servo or teacher -> IK)
JACOBIAN_STATUS = "controller/jacobian_status"  # the servo's state per image

# the scene of the live view
ROBOT_DESCRIPTION = "/robot_description"
TF = "/tf"  # the moving joints' transforms
TF_STATIC = "/tf_static"  # the fixed joints', latched
PRESSURE_CLOUD = "scene/pressure_cloud"
SCENE_MARKERS = "scene/markers"
SCENE_OBJECT = "scene/object"

# the graph's own
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
DESCRIPTION = "/experiment/description"  # the run's description, latched (the runner)
ROSOUT = "/rosout"
PARAMETER_EVENTS = "/parameter_events"

# services, private to their node (/<node>/pause, ...): std_srvs
PAUSE_SERVICE = "~/pause"  # SetBool: true pauses a servo (its safe command held), false resumes
RESET_SERVICE = "~/reset"  # Trigger: a servo or a simulated world back to its start
REARM_SERVICE = "~/rearm"  # Trigger: a servo that halted (a failed step) servos again

# the names of the statuses on /diagnostics: "<node>: <suffix>"
LOOP_SUFFIX = ": loop"  # a simulator's loop timing
FAULTS_SUFFIX = ": faults"  # a simulator's injected faults
STATE_SUFFIX = ": state"  # every other node's state
RUNNER = "experiment_runner"  # the runner's own node
RUNNER_FAULTS = f"{RUNNER}: process faults"  # the nodes the runner killed or restarted


def absolute(topic: str) -> str:
    """The name a bag records ``topic`` under (in the default namespace)."""
    return topic if topic.startswith("/") else "/" + topic
