"""The raw capture: every byte received from (and sent to) each device, with the host
time it arrived, appended as it comes and flushed at once, so that a crash or a pulled
cable loses at most what the operating system had not yet written (fsync every second).
``lamina acquire --replay DIR/raw`` runs the same decoding on it.

Format (docs/formats.md): the magic line ``LAMINA-RAW 1``, a JSON line naming the
streams, then records ``<f64 host time s> <u8 stream> <u8 direction: 0 in, 1 out>
<u32 length> <bytes>`` (direction 2: an event such as ``connect``), little-endian. A cut-off last record is ignored on reading.
"""

from __future__ import annotations

import json
import os
import struct
import threading
import time
from pathlib import Path
from typing import Iterator

from .._errors import InvalidInputError

MAGIC = b"LAMINA-RAW 1\n"
HEAD = struct.Struct("<dBBI")
MAX_RECORD = 1 << 24


class RawWriter:
    """Appends records of several streams to one file, thread-safe."""

    def __init__(self, path: str | os.PathLike, streams: dict[int, str]):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "wb")
        self._fh.write(MAGIC)
        self._fh.write((json.dumps({"streams": {str(k): v for k, v in streams.items()}}) + "\n").encode())
        self._fh.flush()
        self._lock = threading.Lock()
        self._synced = time.monotonic()
        self.bytes = 0

    def write(self, t: float, stream: int, data: bytes, outgoing: bool = False) -> None:
        if not data:
            return
        with self._lock:
            if self._fh.closed:
                return
            self._fh.write(HEAD.pack(t, stream, 1 if outgoing else 0, len(data)))
            self._fh.write(data)
            self._fh.flush()
            self.bytes += HEAD.size + len(data)
            now = time.monotonic()
            if now - self._synced >= 1.0:
                os.fsync(self._fh.fileno())
                self._synced = now

    def mark(self, t: float, stream: int, what: str) -> None:
        """An event of a stream (direction 2): 'connect' starts a new connection."""
        with self._lock:
            if self._fh.closed:
                return
            data = what.encode()
            self._fh.write(HEAD.pack(t, stream, 2, len(data)))
            self._fh.write(data)
            self._fh.flush()

    def close(self) -> None:
        with self._lock:
            if not self._fh.closed:
                self._fh.flush()
                os.fsync(self._fh.fileno())
                self._fh.close()


def read_raw(path: str | os.PathLike) -> tuple[dict[int, str], Iterator[tuple[float, int, int, bytes]]]:
    """(streams, records) of a raw capture; a record is (host time, stream, direction
    0 in / 1 out / 2 event, bytes). Raises ValueError for a file that is not one."""
    path = Path(path)
    fh = open(path, "rb")
    if fh.read(len(MAGIC)) != MAGIC:
        fh.close()
        raise InvalidInputError(f"{path}: not a lamina raw capture (no 'LAMINA-RAW 1' line)")
    try:
        streams = {int(k): v for k, v in json.loads(fh.readline())["streams"].items()}
    except (ValueError, KeyError, TypeError):
        fh.close()
        raise InvalidInputError(f"{path}: line 2: the stream list is not valid JSON") from None

    def records():
        with fh:
            while True:
                h = fh.read(HEAD.size)
                if len(h) < HEAD.size:
                    return
                t, s, d, n = HEAD.unpack(h)
                if n > MAX_RECORD:
                    return
                data = fh.read(n)
                if len(data) < n:
                    return
                yield t, s, d, data

    return streams, records()
