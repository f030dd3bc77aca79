"""A minimal client of Foxglove's WebSocket protocol (subprotocol foxglove.sdk.v1) for the
tests, on the standard library: the opening handshake, text frames (JSON control
messages), binary frames (message data), and masked client frames (RFC 6455)."""
import base64
import json
import os
import socket
import struct

SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01       # binary opcode: subscription id (u32), log time (u64), payload


class FoxgloveClient:

    def __init__(self, host, port, timeout=10.0):
        self.socket = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.socket.sendall((f'GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n'
                             f'Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n'
                             f'Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n').encode())
        self._buffer = b''
        head = self._read_until(b'\r\n\r\n').decode('latin-1')
        status = head.split('\r\n', 1)[0]
        if ' 101 ' not in status + ' ':
            raise ConnectionError(f'handshake refused: {status}')
        self.protocol = next((line.split(':', 1)[1].strip() for line in head.split('\r\n')
                              if line.lower().startswith('sec-websocket-protocol:')), None)

    def _read_exactly(self, count):
        while len(self._buffer) < count:
            chunk = self.socket.recv(65536)
            if not chunk:
                raise ConnectionError('the server closed the connection')
            self._buffer += chunk
        data, self._buffer = self._buffer[:count], self._buffer[count:]
        return data

    def _read_until(self, marker):
        while marker not in self._buffer:
            chunk = self.socket.recv(65536)
            if not chunk:
                raise ConnectionError('the server closed the connection during the handshake')
            self._buffer += chunk
        index = self._buffer.index(marker) + len(marker)
        data, self._buffer = self._buffer[:index], self._buffer[index:]
        return data

    def receive(self):
        """The next data frame: a dict (JSON text frame) or (opcode, bytes) of a binary one."""
        while True:
            first, second = self._read_exactly(2)
            opcode, length = first & 0x0F, second & 0x7F
            if length == 126:
                (length,) = struct.unpack('>H', self._read_exactly(2))
            elif length == 127:
                (length,) = struct.unpack('>Q', self._read_exactly(8))
            mask = self._read_exactly(4) if second & 0x80 else None
            payload = self._read_exactly(length)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            if opcode == 0x1:
                return json.loads(payload)
            if opcode == 0x2:
                return payload[0], payload[1:]
            if opcode == 0x8:
                raise ConnectionError('the server closed the connection')
            if opcode == 0x9:       # ping: answer with pong
                self._send(0xA, payload)

    def _send(self, opcode, payload):
        mask = os.urandom(4)
        header = bytes([0x80 | opcode])
        if len(payload) < 126:
            header += bytes([0x80 | len(payload)])
        elif len(payload) < 65536:
            header += bytes([0x80 | 126]) + struct.pack('>H', len(payload))
        else:
            header += bytes([0x80 | 127]) + struct.pack('>Q', len(payload))
        self.socket.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def send_json(self, message):
        self._send(0x1, json.dumps(message).encode())

    def close(self):
        self.socket.close()


def message_data(payload):
    """(subscription id, log time ns, message bytes) of a MESSAGE_DATA binary frame."""
    subscription, log_time = struct.unpack('<IQ', payload[:12])
    return subscription, log_time, payload[12:]
