"""A TCP port inside the stack's loopback-only namespace, offered outside it.

`--isolated` runs the stack in a network namespace with a loopback of its own, so a
Foxglove app on this machine cannot reach the viewer's server in there. A Unix socket
is not namespaced, so two relays carry each connection across: outside, `relay_out`
listens on the address asked for and connects each client to a Unix socket; inside,
`relay_in` accepts on that socket and connects to the port on the namespace's
loopback. Bytes pass through unchanged; the relays are daemon threads of the two
launcher processes, and end with them.
"""
import socket
import threading
from contextlib import suppress

CHUNK_BYTES = 65536


def _pipe(source, sink):
    """Copy bytes until either side ends, then end both (the other pipe's recv returns)."""
    try:
        while data := source.recv(CHUNK_BYTES):
            sink.sendall(data)
    except OSError:
        pass
    for sock in (source, sink):
        with suppress(OSError):
            sock.shutdown(socket.SHUT_RDWR)
        sock.close()


def _serve(listener, connect):
    """Accept on `listener` for ever: each connection is piped both ways to connect()'s."""
    def accept():
        while True:
            try:
                client, _ = listener.accept()
            except OSError:
                return                     # the listener was closed
            try:
                upstream = connect()
            except OSError:
                client.close()             # nothing listening behind: the client sees EOF
                continue
            for source, sink in ((client, upstream), (upstream, client)):
                threading.Thread(target=_pipe, args=(source, sink), daemon=True).start()
    threading.Thread(target=accept, daemon=True).start()


def relay_out(host, port, unix_path):
    """Listen on (host, port) here; each client reaches `unix_path`. Returns the bound
    port (port 0: a free one)."""
    listener = socket.create_server((host, port))

    def connect():
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(unix_path)
        except OSError:
            sock.close()
            raise
        return sock
    _serve(listener, connect)
    return listener.getsockname()[1]


def relay_in(unix_path, port):
    """Listen on `unix_path`; each connection reaches 127.0.0.1:`port` of this namespace."""
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(unix_path)
    listener.listen()
    _serve(listener, lambda: socket.create_connection(('127.0.0.1', port)))
