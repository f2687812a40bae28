"""The pipes between the master's processes and their children: pickled messages, each after
its length, and the values that may travel in them."""
import os
import pickle
import select
import struct


class MessagePipe:
    """One end of a pipe that carries pickled messages, each after its length (8 bytes),
    between a parent and its child: send, recv, poll and close, as multiprocessing's
    Connection offers them, without that module's imports (some 17 ms at each start of
    each process). recv raises EOFError when the other end is closed, even in the middle
    of a message (a child killed as it wrote); send raises OSError (BrokenPipeError) when
    the reader is gone."""

    _LENGTH = struct.Struct("!Q")

    def __init__(self, fd: int):
        self.fd = fd

    def send(self, message) -> None:
        data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(self._LENGTH.pack(len(data)) + data)
        while view:
            view = view[os.write(self.fd, view):]

    def recv(self):
        length, = self._LENGTH.unpack(self._read(self._LENGTH.size))
        return pickle.loads(self._read(length))

    def _read(self, size: int) -> bytes:
        chunks, left = [], size
        while left:
            chunk = os.read(self.fd, min(left, 1 << 20))
            if not chunk:
                raise EOFError("the other end of the pipe is closed")
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    def poll(self, timeout_s: float = 0.0) -> bool:
        """Whether a message (or the end of the pipe) is there to read, waiting up to
        `timeout_s` [s] for one."""
        return bool(select.select([self.fd], [], [], timeout_s)[0])

    def close(self) -> None:
        """Close this end (once; closing again does nothing)."""
        if self.fd is not None:
            fd, self.fd = self.fd, None
            os.close(fd)

    def __del__(self):
        if getattr(self, "fd", None) is not None:
            self.close()


def portable(value):
    """A value that can travel back in a reply (an error's value may be anything)."""
    return value if isinstance(value, (type(None), bool, int, float, str)) else repr(value)
