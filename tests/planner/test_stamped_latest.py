"""StampedLatest: the planner's store of messages by image stamp, and its waits."""
import threading

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped

from push_planner.graph_environment import StampedLatest


def stamped(sec, value=0.0):
    msg = PointStamped()
    msg.header.stamp = Time(sec=sec)
    msg.point.x = value
    return msg


def test_at_or_before_prefers_the_exact_stamp_then_the_newest_earlier_within_the_floor():
    store = StampedLatest()
    for sec in (3, 5, 9):
        store.add(stamped(sec, sec))
    assert store.wait_for_at_or_before((5, 0), (0, 0), 0.0).point.x == 5
    assert store.wait_for_at_or_before((8, 0), (0, 0), 0.0).point.x == 5      # frames without a push
    assert store.wait_for_at_or_before((8, 0), (6, 0), 0.0) is None           # none of this episode
    assert store.wait_for_at_or_before((2, 0), (0, 0), 0.0) is None


def test_wait_for_takes_a_later_message_with_the_same_stamp_once_accepted():
    store = StampedLatest()
    store.add(stamped(4, -1.0))
    assert store.wait_for((4, 0), 0.0, accept=lambda m: m.point.x > 0).point.x == -1.0   # timed out: the last
    threading.Timer(0.05, store.add, [stamped(4, 2.0)]).start()
    assert store.wait_for((4, 0), 5.0, accept=lambda m: m.point.x > 0).point.x == 2.0
    assert store.wait_for((7, 0), 0.0) is None
