"""The sim re-sends its camera model with every reset (sim_node.publish_camera_model).

A module of its own, so that its sim (publish_rate 0: no stream re-sends) is the only
one in the DDS domain: test_sim_node's module sim streams another camera model.
"""
from ros_helpers import NodeProcess, spin_until
from sim_client import SimClient


def test_each_reset_sends_the_camera_model_again(tmp_path):
    node = NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=tmp_path)   # no stream ticks
    node.wait_until_up()
    client = SimClient('sim_reset_camera_client')
    try:
        assert client.wait_ready(), node.log()
        assert spin_until(client.node, lambda: client.infos, 10), node.log()
        seen = len(client.infos)
        assert client.reset(shape='object2').success
        assert spin_until(client.node, lambda: len(client.infos) > seen, 10), node.log()
        assert client.infos[-1] == client.infos[0]
    finally:
        client.close()
        assert node.interrupt() == 0, node.log()
