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


def test_close_ends_a_running_wait_and_every_later_one_at_once():
    """A stopping planner closes its stores so that its goal thread can be joined."""
    store = StampedLatest()
    store.add(stamped(1, 1.0))
    waiting = threading.Event()
    results = []

    def wait():
        waiting.set()
        results.append(store.wait_for((2, 0), 60.0))

    waiter = threading.Thread(target=wait)
    waiter.start()
    assert waiting.wait(10)
    store.close()
    waiter.join(10)
    assert not waiter.is_alive() and results == [None]
    assert store.wait_for((3, 0), 60.0) is None
    assert store.wait_for_at_or_before((0, 5), (0, 0), 60.0) is None
    assert store.wait_for((1, 0), 60.0).point.x == 1.0     # what it has, it still gives
