"""Shared pytest set-up: every test run gets its own DDS domain, discovery on localhost."""
import os
import random

import pytest

# Set before anything imports rclpy, so that in-process nodes and every subprocess a
# test starts agree. A run picks a domain id of its own so concurrent runs on one
# machine do not see each other's nodes; PUSH_TEST_DOMAIN_ID pins it.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('PUSH_TEST_DOMAIN_ID', str(random.Random(os.getpid()).randint(20, 100)))
os.environ['ROS_DOMAIN_ID'] = os.environ['PUSH_TEST_DOMAIN_ID']


@pytest.fixture(scope='session')
def ros_domain_id():
    """The DDS domain id of this test run."""
    return int(os.environ['ROS_DOMAIN_ID'])
