"""The graph's Fast DDS profile (push_common.dds_profile): applied where the graph keeps
to this machine on Fast DDS and no profile file is chosen; its shared-memory segment is
the one that keeps a stopped reader from starving the others.

Every node takes it itself, so a node started as `ros2 run` starts it, with no launcher,
has the 16 MiB segment, and a user's own profile file wins: read from the segments the
node's process maps, not from its environment."""
import os
import textwrap
import xml.etree.ElementTree as ElementTree

import pytest

from push_common.dds_profile import (PROFILE_VARIABLES, READER_PROFILE, apply_graph_profile, graph_profile_variables,
                                     profile_path, recorder_profile_variables)
from ros_helpers import NodeProcess, shared_memory_segments

LOCAL = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
PROFILE_SEGMENT = 16 * 1024 * 1024


def test_applied_on_localhost_with_fast_dds():
    for env in (LOCAL, dict(LOCAL, RMW_IMPLEMENTATION='rmw_fastrtps_cpp')):
        assert graph_profile_variables(env) == {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())}


def test_apply_sets_it_in_this_process(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    for name in (*PROFILE_VARIABLES, 'RMW_IMPLEMENTATION'):
        monkeypatch.delenv(name, raising=False)
    assert apply_graph_profile() == {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())}
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(profile_path())


@pytest.mark.parametrize('env', [
    dict(LOCAL, FASTRTPS_DEFAULT_PROFILES_FILE='/mine.xml'),
    dict(LOCAL, FASTDDS_DEFAULT_PROFILES_FILE='/mine.xml'),
    dict(LOCAL, RMW_IMPLEMENTATION='rmw_cyclonedds_cpp'),
    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
    {},
])
def test_not_applied_over_a_users_choice_or_off_this_machine(env):
    assert graph_profile_variables(env) == {}


def test_a_recording_process_reads_over_loopback_udp_where_the_graph_profile_applies():
    assert recorder_profile_variables(LOCAL) == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
                                                 'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path(READER_PROFILE))}
    for env in (dict(LOCAL, FASTRTPS_DEFAULT_PROFILES_FILE='/mine.xml'), dict(LOCAL, RMW_IMPLEMENTATION='rmw_cyclonedds_cpp'),
                {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, {}):
        assert recorder_profile_variables(env) == {}, env
    namespace = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ElementTree.parse(profile_path(READER_PROFILE)).getroot()
    assert [d.find('dds:type', namespace).text for d in root.iterfind('.//dds:transport_descriptor', namespace)] \
        == ['UDPv4']
    assert [a.text for a in root.iterfind('.//dds:address', namespace)] == ['127.0.0.1', '127.0.0.1']
    assert root.find('.//dds:useBuiltinTransports', namespace).text == 'false'


def test_the_installed_profile_has_the_large_segment_and_loopback_udp():
    namespace = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ElementTree.parse(profile_path()).getroot()
    descriptors = {descriptor.find('dds:type', namespace).text: descriptor
                   for descriptor in root.iterfind('.//dds:transport_descriptor', namespace)}
    assert int(descriptors['SHM'].find('dds:segment_size', namespace).text) == PROFILE_SEGMENT
    assert [a.text for a in descriptors['UDPv4'].iterfind('.//dds:address', namespace)] == ['127.0.0.1']
    participant = root.find('.//dds:participant', namespace)
    assert participant.get('is_default_profile') == 'true'
    assert participant.find('.//dds:useBuiltinTransports', namespace).text == 'false'


@pytest.fixture
def no_profile_chosen(monkeypatch):
    for name in (*PROFILE_VARIABLES, 'RMW_IMPLEMENTATION'):
        monkeypatch.delenv(name, raising=False)


def test_a_node_started_on_its_own_has_the_graph_profiles_segment(no_profile_chosen, tmp_path):
    sim = NodeProcess('push_sim', 'sim', log_dir=tmp_path)
    try:
        sim.wait_until_up()
        sizes = shared_memory_segments(sim.process.pid).values()
        # Fast DDS's default segment is 512 KiB; this test's own process has that one.
        assert max(sizes) >= PROFILE_SEGMENT, f'segments mapped by the sim: {sizes}'
    finally:
        assert sim.interrupt() == 0, sim.log()


def test_a_users_profile_file_wins(no_profile_chosen, tmp_path, monkeypatch):
    profile = tmp_path / 'mine.xml'
    profile.write_text(textwrap.dedent("""\
        <?xml version="1.0" encoding="UTF-8" ?>
        <dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
          <profiles>
            <transport_descriptors>
              <transport_descriptor>
                <transport_id>mine</transport_id>
                <type>SHM</type>
                <segment_size>2097152</segment_size>
              </transport_descriptor>
            </transport_descriptors>
            <participant profile_name="mine" is_default_profile="true">
              <rtps>
                <userTransports><transport_id>mine</transport_id></userTransports>
                <useBuiltinTransports>false</useBuiltinTransports>
              </rtps>
            </participant>
          </profiles>
        </dds>
        """))
    monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', str(profile))
    sim = NodeProcess('push_sim', 'sim', log_dir=tmp_path)
    try:
        sim.wait_until_up()
        sizes = shared_memory_segments(sim.process.pid).values()
        assert 2 * 1024 * 1024 <= max(sizes) < PROFILE_SEGMENT, f'segments mapped by the sim: {sizes}'
    finally:
        assert sim.interrupt() == 0, sim.log()
