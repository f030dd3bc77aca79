"""No DDS (RTPS) packet leaves loopback while nodes talk.

A raw AF_PACKET socket sees every frame on every interface; RTPS datagrams start with
the magic b'RTPS'. The test counts them per interface while two processes exchange
messages: some must be seen on `lo` (so the sniffer works) and none anywhere else.
"""
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
import rclpy
from std_msgs.msg import String

from ros_helpers import python_process, spin_until

ETH_P_ALL = 0x0003


def _rtps_payload(frame):
    """True if an Ethernet frame carries a UDP datagram whose payload starts with RTPS."""
    if len(frame) < 14:
        return False
    ethertype = struct.unpack('!H', frame[12:14])[0]
    if ethertype == 0x0800:
        ihl = (frame[14] & 0x0F) * 4
        if frame[14 + 9] != 17:
            return False
        udp = 14 + ihl
    elif ethertype == 0x86DD:
        if frame[14 + 6] != 17:
            return False
        udp = 14 + 40
    else:
        return False
    return frame[udp + 8:udp + 12] == b'RTPS'


class RtpsSniffer(threading.Thread):

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        self.sock.settimeout(0.2)
        self.counts = {}
        self.running = True

    def run(self):
        while self.running:
            try:
                frame, address = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            if _rtps_payload(frame):
                self.counts[address[0]] = self.counts.get(address[0], 0) + 1

    def stop(self):
        self.running = False
        self.join()
        self.sock.close()


@pytest.fixture
def sniffer():
    try:
        sniffer = RtpsSniffer()
    except PermissionError:
        pytest.skip('sniffing needs CAP_NET_RAW (root): run the tests as root to check this')
    sniffer.start()
    yield sniffer
    sniffer.stop()


def test_no_rtps_packet_leaves_loopback(sniffer, tmp_path):
    talker = python_process(Path(__file__).with_name('talker.py'), log_dir=tmp_path)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('dds_locality_listener', context=context)
    heard = []
    node.create_subscription(String, '/dds_locality', heard.append, 10)
    try:
        assert spin_until(node, lambda: len(heard) >= 5, 30), talker.log()
        time.sleep(1.0)  # let periodic discovery traffic flow as well
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        talker.interrupt()
    assert sniffer.counts.get('lo', 0) > 0, f'sniffer saw no RTPS on lo at all: {sniffer.counts}'
    outside = {iface: n for iface, n in sniffer.counts.items() if iface != 'lo'}
    assert not outside, f'RTPS packets left loopback: {outside}'
