"""The graph's Fast DDS profile: applied where the graph keeps to this machine on Fast
DDS and no profile file is chosen; its shared-memory segment is the one that keeps a
stopped reader from starving the others."""
import xml.etree.ElementTree as ElementTree

import pytest

from push_bringup.dds_profile import profile_path, with_graph_profile

LOCAL = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}


def test_applied_on_localhost_with_fast_dds():
    for env in (LOCAL, dict(LOCAL, RMW_IMPLEMENTATION='rmw_fastrtps_cpp')):
        assert with_graph_profile(env)['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(profile_path())
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in LOCAL       # a copy, not the caller's dict


@pytest.mark.parametrize('env', [
    dict(LOCAL, FASTRTPS_DEFAULT_PROFILES_FILE='/mine.xml'),
    dict(LOCAL, FASTDDS_DEFAULT_PROFILES_FILE='/mine.xml'),
    dict(LOCAL, RMW_IMPLEMENTATION='rmw_cyclonedds_cpp'),
    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
    {},
])
def test_not_applied_over_a_users_choice_or_off_this_machine(env):
    assert with_graph_profile(env).get('FASTRTPS_DEFAULT_PROFILES_FILE') == env.get('FASTRTPS_DEFAULT_PROFILES_FILE')


def test_the_installed_profile_has_the_large_segment_and_loopback_udp():
    namespace = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ElementTree.parse(profile_path()).getroot()
    descriptors = {d.find('dds:type', namespace).text: d for d in root.iterfind('.//dds:transport_descriptor', namespace)}
    assert int(descriptors['SHM'].find('dds:segment_size', namespace).text) == 16 * 1024 * 1024
    assert [a.text for a in descriptors['UDPv4'].iterfind('.//dds:address', namespace)] == ['127.0.0.1']
    participant = root.find('.//dds:participant', namespace)
    assert participant.get('is_default_profile') == 'true'
    assert participant.find('.//dds:useBuiltinTransports', namespace).text == 'false'
