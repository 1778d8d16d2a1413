"""Intra-process delivery between the nodes of one process (graph_container --intra-process): the
subscriber is called inside the publisher's publish, the middleware's copy is dropped, messages
from publishers outside the bus still come through the middleware."""
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from std_msgs.msg import Float64MultiArray

from tactile_servo.ros.intra_process import IntraProcessBus
from tactile_servo.ros.qos import reliable
from tactile_servo.run.processes import isolate_ros_environment, wait_until

pytestmark = pytest.mark.nodes


def stamped(sec: int) -> Odometry:
    msg = Odometry()
    msg.header.stamp.sec = sec
    return msg


def test_a_linked_subscriber_is_called_in_the_publish_and_gets_each_message_once():
    isolate_ros_environment()
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        source = rclpy.create_node("source", context=context)
        sink = rclpy.create_node("sink", context=context)
        outsider = rclpy.create_node("outsider", context=context)  # not on the bus
        got: list[int] = []
        pub = source.create_publisher(Odometry, "odom", reliable())
        sink.create_subscription(Odometry, "odom", lambda m: got.append(m.header.stamp.sec),
                                 reliable())
        source.create_publisher(Float64MultiArray, "record", reliable())  # no header: not linked
        sink.create_subscription(Float64MultiArray, "record", lambda m: None, reliable())
        other = outsider.create_publisher(Odometry, "odom", reliable())
        bus = IntraProcessBus([source, sink])
        assert bus.linked == [("/odom", "source", "sink")]
        executor = EventsExecutor(context=context)
        for node in (source, sink, outsider):
            executor.add_node(node)
        assert wait_until(lambda: executor.spin_once(timeout_sec=0.01) or (
            pub.get_subscription_count() == 1 and other.get_subscription_count() == 1), 20.0,
            poll_s=0.0)
        pub.publish(stamped(1))
        assert got == [1]  # before any spinning: called inside publish
        # the middleware's copy arrives and is dropped
        assert wait_until(lambda: executor.spin_once(timeout_sec=0.01) or bus.dropped == 1,
                          20.0, poll_s=0.0)
        other.publish(stamped(2))  # from outside the bus: through the middleware
        assert wait_until(lambda: executor.spin_once(timeout_sec=0.01) or len(got) == 2, 20.0,
                          poll_s=0.0)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
        assert got == [1, 2] and bus.dropped == 1
    finally:
        rclpy.try_shutdown(context=context)
