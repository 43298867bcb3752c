"""Misbehaving Foxglove clients made of raw sockets: what a broken or hostile viewer sends."""
import base64
import os
import socket
import struct

SUBPROTOCOL = 'foxglove.sdk.v1'


def handshake(port, subprotocol=SUBPROTOCOL, timeout_s=10.0):
    """A socket past the WebSocket upgrade; (socket, the server's response head)."""
    sock = socket.create_connection(('127.0.0.1', port), timeout=timeout_s)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f'GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n'
                  f'Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n'
                  f'Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {subprotocol}\r\n'
                  '\r\n').encode())
    head = b''
    while b'\r\n\r\n' not in head:
        chunk = sock.recv(4096)
        if not chunk:
            break
        head += chunk
    return sock, head.split(b'\r\n\r\n')[0].decode(errors='replace')


def frame(opcode, payload, length=None):
    """A masked client frame (FIN set); `length` may claim more than the payload holds."""
    length = len(payload) if length is None else length
    mask = os.urandom(4)
    if length < 126:
        head = struct.pack('!BB', 0x80 | opcode, 0x80 | length)
    elif length < 65536:
        head = struct.pack('!BBH', 0x80 | opcode, 0x80 | 126, length)
    else:
        head = struct.pack('!BBQ', 0x80 | opcode, 0x80 | 127, length)
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def garbage_client(port, rounds=50):
    """Valid frames with invalid content: bad JSON, unknown ops and binary opcodes,
    subscriptions to channels that do not exist; then a clean close."""
    sock, head = handshake(port)
    for i in range(rounds):
        sock.sendall(frame(0x1, b'{not json' * 3))
        sock.sendall(frame(0x1, b'{"op": "nonsense", "x": %d}' % i))
        sock.sendall(frame(0x1, b'{"op": "subscribe", "subscriptions": [{"id": %d, '
                                b'"channelId": 987654}]}' % i))
        sock.sendall(frame(0x2, bytes([0xEE]) + os.urandom(40)))
    sock.sendall(frame(0x8, struct.pack('!H', 1000)))
    sock.close()
    return head


def mid_frame_client(port):
    """Announces a 4000-byte frame, sends 10 bytes of it and drops the connection."""
    sock, head = handshake(port)
    sock.sendall(frame(0x2, os.urandom(4000))[:16])
    sock.close()
    return head


def not_websocket_client(port):
    """Bytes that are not HTTP at all."""
    with socket.create_connection(('127.0.0.1', port), timeout=10) as sock:
        sock.sendall(os.urandom(512))
