"""Shared pytest set-up: DDS discovery on localhost, and a DDS domain of its own for
every test module.

Each module gets a fresh ROS_DOMAIN_ID, so nodes (and transient-local data) a module
leaves behind while shutting down can never reach the next module's nodes, and
concurrent runs on one machine do not see each other. PUSH_TEST_DOMAIN_ID pins the
first domain of a run.
"""
import itertools
import os
import random

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
_FIRST_DOMAIN = int(os.environ.get('PUSH_TEST_DOMAIN_ID', random.Random(os.getpid()).randint(1, 200)))
_MODULES = itertools.count()
# Fast DDS maps domain d to UDP port 7400 + 250 d: valid domains are 0..232.
_DOMAINS = 232
os.environ['ROS_DOMAIN_ID'] = str(_FIRST_DOMAIN)


@pytest.fixture(scope='module', autouse=True)
def ros_domain_id():
    """The DDS domain id of this test module (set before its fixtures start nodes)."""
    domain = (_FIRST_DOMAIN + next(_MODULES)) % _DOMAINS + 1
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    return domain
