"""No DDS (RTPS) packet leaves loopback while nodes talk.

A raw AF_PACKET socket sees every frame on every interface; RTPS datagrams start with
the magic b'RTPS'. The test counts them per interface while two processes exchange
messages: some must be seen on `lo` (so the sniffer works) and none anywhere else.
"""
import signal
import socket
import struct
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import rclpy
from std_msgs.msg import String

from push_bringup.recorder_supervisor import child_pids
from push_common.dds_profile import PROFILE_VARIABLES, profile_path
from ros_helpers import flushed_messages, python_process, shared_memory_segments, spin_until

ETH_P_ALL = 0x0003
BUILTIN_TRANSPORTS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="builtin_transports" is_default_profile="true"><rtps/></participant>
  </profiles>
</dds>
"""


def _rtps_payload(frame):
    """The RTPS message an Ethernet frame carries in a UDP datagram, or None."""
    if len(frame) < 14:
        return None
    ethertype = struct.unpack('!H', frame[12:14])[0]
    if ethertype == 0x0800:
        ihl = (frame[14] & 0x0F) * 4
        if frame[14 + 9] != 17:
            return None
        udp = 14 + ihl
    elif ethertype == 0x86DD:
        if frame[14 + 6] != 17:
            return None
        udp = 14 + 40
    else:
        return None
    payload = frame[udp + 8:]
    return payload if payload[:4] == b'RTPS' else None


SPDP_WRITER = bytes.fromhex('000100c2')     # ENTITYID_SPDP_BUILTIN_PARTICIPANT_WRITER
DATA = 0x15


def participant_announcement(message):
    """The GUID prefix of the participant if an RTPS message carries its SPDP
    announcement (a DATA submessage from the builtin participant writer), else None."""
    offset = 20                         # 'RTPS', version, vendor id, GUID prefix (12 bytes)
    while offset + 4 <= len(message):
        kind, flags = message[offset], message[offset + 1]
        length = int.from_bytes(message[offset + 2:offset + 4], 'little' if flags & 1 else 'big')
        body = message[offset + 4:]
        if kind == DATA and body[8:12] == SPDP_WRITER:      # extra flags, inline QoS offset, reader id, writer id
            return message[8:20]
        if length == 0:                 # the last submessage runs to the end
            break
        offset += 4 + length
    return None


class RtpsSniffer(threading.Thread):

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        self.sock.settimeout(0.2)
        self.counts = {}
        self.announcements = []         # GUID prefixes of SPDP announcements, in order seen
        self.seen = threading.Condition()   # notified on every RTPS message
        self.running = True

    def run(self):
        while self.running:
            try:
                frame, address = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            message = _rtps_payload(frame)
            if message is not None:
                with self.seen:
                    self.counts[address[0]] = self.counts.get(address[0], 0) + 1
                    participant = participant_announcement(message)
                    if participant is not None:
                        self.announcements.append(participant)
                    self.seen.notify_all()

    def wait_until(self, predicate, timeout):
        """Whether predicate() became true within `timeout` s, checked at each RTPS
        message seen (the graph's own traffic paces the checks)."""
        with self.seen:
            return self.seen.wait_for(predicate, timeout)

    def assert_two_participants_announce(self, timeout=30):
        """Wait for a participant announcement (SPDP, every few seconds) of two
        participants from now on: the periodic discovery traffic, which a wrong setting
        would multicast on the network interface."""
        matched = len(self.announcements)
        assert self.wait_until(lambda: len(set(self.announcements[matched:])) >= 2, timeout), \
            f'{len(set(self.announcements))} participants announced, none twice'

    def assert_loopback_only(self):
        assert self.counts.get('lo', 0) > 0, f'sniffer saw no RTPS on lo at all: {self.counts}'
        outside = {iface: n for iface, n in self.counts.items() if iface != 'lo'}
        assert not outside, f'RTPS packets left loopback: {outside}'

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


@pytest.mark.parametrize('graph_profile', [False, True], ids=['builtin transports', 'the graph profile'])
def test_no_rtps_packet_leaves_loopback(sniffer, tmp_path, monkeypatch, graph_profile):
    # The talker process reads the file (this process's participants may not: Fast DDS
    # loads it once a process). Without one the talker would take the graph's profile,
    # as every node does (push_common.dds_profile): Fast DDS's builtin transports come
    # from a profile file of a user's that keeps them.
    if graph_profile:
        monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', str(profile_path()))
    else:
        builtin = tmp_path / 'builtin_transports.xml'
        builtin.write_text(BUILTIN_TRANSPORTS_PROFILE)
        monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', str(builtin))
    talker = python_process(Path(__file__).with_name('talker.py'), log_dir=tmp_path)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('dds_locality_listener', context=context)
    heard = []
    node.create_subscription(String, '/dds_locality', heard.append, 10)
    try:
        assert spin_until(node, lambda: len(heard) >= 5, 30), talker.log()
        # The talker runs with the transports this case is about: its own segment is the
        # graph profile's 16 MiB one, or Fast DDS's 512 KiB.
        largest = max(shared_memory_segments(talker.process.pid).values())
        assert (largest >= 16 * 1024 * 1024) == graph_profile, f'largest segment of the talker: {largest} bytes'
        sniffer.assert_two_participants_announce()   # after they matched
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        talker.interrupt()
    sniffer.assert_loopback_only()


def test_a_recorder_reads_over_udp_on_loopback_only(sniffer, tmp_path, monkeypatch):
    # The recording process takes push_common.dds_profile.recorder_profile_variables: no
    # shared memory (stopped while it takes a message, a shared-memory reader blocks the
    # writers), so the discovery range SYSTEM_DEFAULT, and UDP on 127.0.0.1 only.
    for name in PROFILE_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    talker = python_process(Path(__file__).with_name('talker.py'), log_dir=tmp_path)   # the graph profile
    bag = tmp_path / 'locality'
    log = open(tmp_path / 'recorder.log', 'w+')
    recorder = subprocess.Popen([sys.executable, '-m', 'push_bringup.recorder', '/dds_locality', '-o', str(bag)],
                                stdout=log, stderr=subprocess.STDOUT)

    def recorded():
        return sum(flushed_messages(path, '/dds_locality') for path in bag.glob('*.mcap'))

    try:
        assert sniffer.wait_until(lambda: recorded() >= 5, 60), (talker.log(), open(log.name).read())
        (recording,) = child_pids(recorder.pid)
        with open(f'/proc/{recording}/maps') as maps:
            shared = {line.split()[5] for line in maps if '/dev/shm/fastrtps' in line}
        assert not shared, f'the recording process maps shared memory: {sorted(shared)}'
        sniffer.assert_two_participants_announce()
    finally:
        recorder.send_signal(signal.SIGINT)
        recorder.wait(20)
        talker.interrupt()
        log.close()
    sniffer.assert_loopback_only()
