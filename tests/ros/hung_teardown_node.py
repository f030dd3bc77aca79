"""A node whose teardown never ends, as a DDS participant that livelocks in its
destruction does (push_common.node_main's TEARDOWN_TIMEOUT): it creates the file named
by its first argument once it is built, then hangs in destroy_node."""
import pathlib
import sys
import threading

from rclpy.node import Node

from push_common.node_main import run_node


class HungTeardown(Node):
    def __init__(self):
        super().__init__('hung_teardown')
        pathlib.Path(sys.argv[1]).touch()

    def destroy_node(self):
        hang_in_teardown()


def hang_in_teardown():
    threading.Event().wait()


if __name__ == '__main__':
    run_node(HungTeardown, args=sys.argv[2:])
