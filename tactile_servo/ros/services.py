"""The services a running node offers a user (std_srvs), MoveIt Servo style: pause and resume a
servo, reset it or its simulated world, re-arm a servo that halted.

Each is a node-private name (:data:`~tactile_servo.ros.topics.PAUSE_SERVICE`, ...: ``ros2
service call /pid_controller/pause std_srvs/srv/SetBool "{data: true}"``). The node's core
object does the work (its ``pause``, ``reset``, ``rearm``: the rules live there, not here); a
call is answered with the core's own account of what happened, and the node's state on
``/diagnostics`` says it at once. A call the core refuses (ValueError: re-arming a servo that
has not halted) is answered ``success: false`` with the reason.
"""
from __future__ import annotations

from typing import Callable

from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger

from tactile_servo.ros import topics

__all__ = ["offer_pause", "offer_trigger"]


def offer_pause(node: Node, pause: Callable[[bool], str], after: Callable[[str], None]):
    """``~/pause`` (SetBool): ``pause(data)`` pauses (true) or resumes (false); ``after`` gets
    its message (the node's state)."""

    def call(request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        response.message = pause(bool(request.data))
        response.success = True
        node.get_logger().info(response.message)
        after(response.message)
        return response

    return node.create_service(SetBool, topics.PAUSE_SERVICE, call)


def offer_trigger(node: Node, name: str, action: Callable[[], str],
                  after: Callable[[str], None]):
    """A Trigger service ``name`` (``~/reset``, ``~/rearm``) running ``action()``."""

    def call(request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            response.message = action()
            response.success = True
        except ValueError as exc:  # the core refuses: say why, change nothing
            response.message = str(exc)
            response.success = False
        node.get_logger().info(f"{name}: {response.message}")
        if response.success:
            after(response.message)
        return response

    return node.create_service(Trigger, name, call)
