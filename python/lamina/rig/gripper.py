"""The Schunk PG 70 over RS-232 (Schunk Motion Protocol, frames by the core's codec):
reference, move to an opening, stop, acknowledge, get state. pyserial opens a real
serial port; a pseudo-terminal (the emulator's) is opened as a plain file.
"""

from __future__ import annotations

import os
import select
import struct
import time

from .. import _lamina
from .._errors import InvalidInputError, LaminaError
from .urls import DeviceUrl

ANSWER_TIMEOUT = 1.0


class GripperError(LaminaError):
    pass


class PG70:
    def __init__(self, read, write, close, module_id: int = 12, name: str = "pg70"):
        self._read, self._write, self._close = read, write, close
        self.id = module_id
        self.name = name
        self._buf = b""

    @classmethod
    def open(cls, url: DeviceUrl) -> "PG70":
        mid = int(url.option("id", "12") or 12)
        baud = int(url.option("baud", "9600") or 9600)
        try:
            import serial  # pyserial

            s = serial.Serial(url.path, baudrate=baud, timeout=0.05)
            return cls(lambda: s.read(256), s.write, s.close, mid, str(url))
        except ImportError:
            pass
        except Exception as e:  # a pty is not a serial port to pyserial on every system
            if not url.path.startswith("/dev/pts/"):
                raise GripperError(f"{url}: cannot open the serial port: {e}") from None
        fd = os.open(url.path, os.O_RDWR | os.O_NOCTTY)

        def read():
            r, _, _ = select.select([fd], [], [], 0.05)
            return os.read(fd, 256) if r else b""

        return cls(read, lambda b: os.write(fd, b), lambda: os.close(fd), mid, str(url))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._close()

    def _call(self, what: str, position_mm: float = 0.0) -> tuple[int, bytes]:
        frame = _lamina.smp_command(what, self.id, position_mm)
        self._write(frame)
        cmd = frame[3]
        deadline = time.monotonic() + ANSWER_TIMEOUT
        while time.monotonic() < deadline:
            self._buf += self._read()
            while self._buf:
                try:
                    fr = _lamina.smp_decode(self._buf)
                except _lamina.TelegramError:
                    self._buf = self._buf[1:]
                    continue
                if fr is None:
                    break
                group, mid, c, data, used = fr
                self._buf = self._buf[used:]
                if group == 0x03:
                    raise GripperError(f"{self.name}: the gripper reports error 0x{data[0] if data else 0:02X}")
                if mid == self.id and c == cmd:
                    return c, bytes(data)
        raise GripperError(f"{self.name}: no answer to {what} within {ANSWER_TIMEOUT:g} s")

    def reference(self) -> None:
        self._call("reference")

    def move_to(self, opening_mm: float) -> None:
        if not 0.0 <= opening_mm <= 69.0:
            raise InvalidInputError(f"PG 70 opening {opening_mm} mm outside 0–69 mm")
        self._call("move_pos", opening_mm)

    def stop(self) -> None:
        self._call("stop")

    def acknowledge(self) -> None:
        self._call("acknowledge")

    def state(self) -> dict:
        _, d = self._call("get_state")
        if len(d) < 14:
            raise GripperError(f"{self.name}: short state answer ({len(d)} bytes)")
        pos, vel, cur = struct.unpack("<fff", d[:12])
        return {"position_mm": pos, "velocity": vel, "current": cur, "state": d[12], "error": d[13]}


def play_gripper(rows, gripper: PG70, speed: float = 1.0, min_step_mm: float = 0.5,
                 clock=time.monotonic, sleep=time.sleep) -> list[tuple[float, float]]:
    """Sends the gripper column of a `lamina pick` trajectory (rows ``t, q1…q6, gripper
    (m), phase``) to the PG 70 in real time (``speed`` × faster): a move whenever the
    commanded opening changes by ``min_step_mm``. Returns the (t, mm) commands sent."""
    sent: list[tuple[float, float]] = []
    last = None
    t0 = clock()
    for r in rows:
        mm = float(min(69.0, max(0.0, r[7] * 1000.0)))
        if last is not None and abs(mm - last) < min_step_mm:
            continue
        due = t0 + r[0] / speed
        while clock() < due:
            sleep(min(0.01, max(0.0, due - clock())))
        gripper.move_to(mm)
        sent.append((float(r[0]), mm))
        last = mm
    return sent
