"""Device URLs: which device, where, and with which options.

``lms4000://HOST[:PORT][?cola=a|b&level=3&password=HASH&remission=1&encoder=1&range=70,110&encoder_sync=x,10]``,
``lms400://HOST[:PORT][?…]``, ``rtde://HOST[:PORT][?frequency=500&tcp=x,y,z,rx,ry,rz&laser=do0]``,
``rsi://[HOST]:PORT`` (lamina listens; HOST defaults to 127.0.0.1),
``poses://HOST:PORT`` (lamina connects and reads pose lines),
``poses+udp://[HOST]:PORT`` (lamina listens for pose-line datagrams),
``pg70:///dev/ttyUSB0[?id=12&baud=9600]``.

A password (the SOPAS hash) never appears in ``str(url)``, logs or reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from urllib.parse import parse_qsl, urlsplit

from .._errors import InvalidInputError

DEFAULT_PORTS = {"lms4000": 2111, "lms400": 2111, "rtde": 30004}
SCANNERS = ("lms4000", "lms400")
ARMS = ("rtde", "rsi", "poses", "poses+udp")
LISTENERS = ("rsi", "poses+udp")
SECRET_KEYS = ("password",)


@dataclass(frozen=True)
class DeviceUrl:
    scheme: str
    host: str
    port: int
    path: str = ""
    options: dict[str, str] = field(default_factory=dict)

    def option(self, key: str, default: str | None = None) -> str | None:
        return self.options.get(key, default)

    @property
    def laser_bit(self) -> int | None:
        """``?laser=doN``: the controller's digital output that is on while the laser is."""
        from .streams import laser_bit

        return laser_bit(self.option("laser"))

    def __str__(self) -> str:
        q = "&".join(f"{k}={'***' if k in SECRET_KEYS else v}" for k, v in sorted(self.options.items()))
        where = self.path if self.scheme == "pg70" else f"{self.host}:{self.port}"
        return f"{self.scheme}://{where}" + (f"?{q}" if q else "")

    __repr__ = __str__


def parse_url(text: str) -> DeviceUrl:
    """Parses a device URL; a ValueError says what is wrong."""
    if "://" not in text:
        raise InvalidInputError(f"'{text}' is not a device URL (lms4000://HOST, lms400://HOST, rtde://HOST, rsi://:PORT, poses://HOST:PORT)")
    u = urlsplit(text)
    scheme = u.scheme.lower()
    known = SCANNERS + ARMS + ("pg70",)
    if scheme not in known:
        raise InvalidInputError(f"{text}: unknown device '{scheme}' (one of {', '.join(known)})")
    opts = dict(parse_qsl(u.query, keep_blank_values=True))
    if scheme == "pg70":
        if not u.path:
            raise InvalidInputError(f"{text}: pg70 needs a serial device, e.g. pg70:///dev/ttyUSB0")
        return DeviceUrl(scheme, "", 0, u.path, opts)
    try:
        port = u.port
    except ValueError:
        raise InvalidInputError(f"{text}: the port is not a number") from None
    host = u.hostname or ""
    if scheme in LISTENERS:
        host = host or "127.0.0.1"
        if port is None:
            raise InvalidInputError(f"{text}: {scheme} needs the port to listen on, e.g. {scheme}://:49152")
    elif not host:
        raise InvalidInputError(f"{text}: no host")
    if port is None:
        if scheme not in DEFAULT_PORTS:
            raise InvalidInputError(f"{text}: {scheme} needs a port")
        port = DEFAULT_PORTS[scheme]
    if not 0 < port < 65536:
        raise InvalidInputError(f"{text}: port {port} out of range")
    if scheme in SCANNERS and opts.get("cola", "b").lower() not in ("a", "b"):
        raise InvalidInputError(f"{text}: cola must be a or b")
    from .streams import laser_bit

    # option: (the device it belongs to, what else is said, its parser)
    checked = {"laser": ("rtde", "laser= needs an arm stream with digital outputs (rtde://)", laser_bit),
               "encoder_sync": ("lms4000", "encoder_sync= needs the LMS4000's encoder input", parse_encoder_sync),
               "range": ("lms4000", "range= is an LMS4000 setting (LMPoutputRange)", parse_range)}
    for key, (device, wrong_device, parse) in checked.items():
        if key not in opts:
            continue
        if scheme != device:
            raise InvalidInputError(f"{text}: {wrong_device}")
        try:
            parse(opts[key])
        except ValueError as e:
            raise InvalidInputError(f"{text}: {e}") from None
    return DeviceUrl(scheme, host, port, "", opts)


def parse_range(text: str | None) -> tuple[int, int, int | None] | None:
    """``?range=START,STOP[,STEP]`` (degrees, SOPAS convention) → 1/10000° integers."""
    if not text:
        return None
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) not in (2, 3) or not v[0] < v[1]:
        raise InvalidInputError(f"range={text}: give START,STOP[,STEP] in degrees with START < STOP (e.g. range=70,110)")
    return round(v[0] * 1e4), round(v[1] * 1e4), (round(v[2] * 1e4) if len(v) == 3 else None)


def parse_encoder_sync(text: str | None) -> tuple[tuple[float, float, float], float] | None:
    """``?encoder_sync=AXIS,TICKS_PER_MM``: the encoder wired to the scanner counts the
    tool's travel along AXIS of the base frame (``x``, ``y``, ``z`` or three numbers)
    at TICKS_PER_MM → (unit axis, ticks per metre)."""
    if not text:
        return None
    parts = text.split(",")
    named = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
    try:
        if len(parts) == 2 and parts[0].lower() in named:
            axis, k = named[parts[0].lower()], float(parts[1])
        elif len(parts) == 4:
            x, y, z = (float(v) for v in parts[:3])
            axis, k = (x, y, z), float(parts[3])
        else:
            raise ValueError
    except ValueError:
        raise InvalidInputError(f"encoder_sync={text}: give AXIS,TICKS_PER_MM, AXIS x, y, z or three numbers "
                         "(e.g. encoder_sync=x,10)") from None
    n = sum(v * v for v in axis) ** 0.5
    if not n > 0 or not k > 0 or k != k:
        raise InvalidInputError(f"encoder_sync={text}: the axis must not be zero and the ticks per mm positive")
    return (axis[0] / n, axis[1] / n, axis[2] / n), k * 1000.0
