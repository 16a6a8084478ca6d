"""The frames of the worker protocol: a length header, then a pickle.

The :class:`~qubo_bench.sandbox.process.Sandbox` (the parent) and the worker process
(:mod:`qubo_bench.sandbox.worker`) exchange messages as frames: an 8-byte big-endian length,
then that many bytes of pickle.
"""

from __future__ import annotations

import pickle
import struct

__all__ = ["FRAME_HEADER", "encode_frame", "write_frame", "read_frame"]

#: Every message is this header (the pickle's length) followed by the pickle.
FRAME_HEADER = struct.Struct(">Q")


def encode_frame(message) -> bytes:
    """``message`` as one frame of the worker protocol."""
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    return FRAME_HEADER.pack(len(data)) + data


def write_frame(stream, message) -> None:
    """Write ``message`` as one frame to a binary stream and flush it."""
    stream.write(encode_frame(message))
    stream.flush()


def read_frame(stream):
    """One message from a blocking binary stream; None at end of file."""
    header = stream.read(FRAME_HEADER.size)
    if len(header) < FRAME_HEADER.size:
        return None
    (length,) = FRAME_HEADER.unpack(header)
    data = stream.read(length)
    if len(data) < length:
        return None
    return pickle.loads(data)
