"""Scans to points while the rig runs, in bounded memory: the clocks refitted on a
sliding window, each scan projected as soon as the arm's samples cover its last ray.
What `lamina acquire` does at the end over the whole recording, done as it goes — for
the load benchmark and live consumers (`lamina live lms4000://…`).

The work is the core's ``OnlineSync`` (``lamina::timing``): the last `window_s` seconds
of clock samples and arm poses, the scans still waiting for arm samples (at most
`max_pending`), constant work per scan (the pose track is built over the few arm
samples around the scans that are ready, not the window). This wrapper keeps the
``Scan`` records of the waiting scans and the statistics.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .. import _lamina
from .._lamina import HandEye, Scanner
from .streams import RANGE_LIMITS, ArmSample, Scan


@dataclass
class OnlineStats:
    scans: int = 0
    points: int = 0
    dropped_no_pose: int = 0
    latency_s: list[float] = field(default_factory=list)   # telegram arrival → points, per scan
    cpu_s: float = 0.0                                       # thread CPU spent here
    refits: int = 0


class OnlineAssembler:
    """Feed it scans and arm samples (any threads); it calls ``on_points(scans, cloud)``,
    or ``on_ready(scan, first_pose, last_pose, t_first)`` for a consumer that projects
    itself (a live session). The fits, the waiting scans and the projection are the
    core's (``OnlineSync``): one call per scan or sample, the GIL released while it works."""

    def __init__(self, kind: str, hand_eye: HandEye | None = None, window_s: float = 20.0, refit_s: float = 0.5,
                 on_points: Callable[[list[Scan], _lamina.Cloud], None] | None = None, clock: Callable[[], float] = time.monotonic,
                 on_ready: Callable[[Scan, np.ndarray, np.ndarray, float], None] | None = None,
                 max_pending: int = 4096):
        self.kind, self.he = kind, hand_eye or HandEye()
        self.window_s, self.refit_s, self.max_pending = window_s, refit_s, max_pending
        self.on_points, self.on_ready = on_points, on_ready
        self.clock = clock
        self.stats = OnlineStats()
        self._lock = threading.Lock()
        self._sync: _lamina.OnlineSync | None = None
        self._scans: dict[int, Scan] = {}    # waiting in the core, by id
        self._next_id = 0
        self._scanner: Scanner | None = None
        self._early: deque = deque(maxlen=4096)   # arm samples before the first scan

    @property
    def fits(self):
        """(scanner fit, arm fit) of the last refit, or (None, None)."""
        return (None, None) if self._sync is None else self._sync.fits

    def add_sample(self, a: ArmSample) -> None:
        t_cpu = time.thread_time()
        with self._lock:
            if self._sync is not None:
                self._sync.add_sample(a.stamp, a.host, tuple(a.pose))
            else:
                self._early.append(a)
        self.stats.cpu_s += time.thread_time() - t_cpu
        if self._scans:
            self._drain()

    def add_scan(self, s: Scan) -> None:
        t_cpu = time.thread_time()
        with self._lock:
            if self._sync is None:
                n = len(s.ranges)
                lo, hi = RANGE_LIMITS[self.kind]
                self._scanner = Scanner(s.start_deg, s.start_deg + (n - 1) * s.step_deg, s.step_deg, lo, hi,
                                        s.scan_hz or 1.0)
                period = 1.0 / (s.scan_hz if s.scan_hz > 0 else 190.0)
                self._sync = _lamina.OnlineSync(self._scanner.start_deg / 360.0 * period,
                                                self._scanner.end_deg / 360.0 * period, window_s=self.window_s,
                                                refit_s=self.refit_s, max_pending=self.max_pending,
                                                scanner=self._scanner, hand_eye=self.he)
                for e in self._early:
                    self._sync.add_sample(e.stamp, e.host, tuple(e.pose))
                self._early.clear()
            i = self._next_id
            self._next_id += 1
            self._sync.add_scan(i, s.t_start_us * 1e-6, s.t_tx_us * 1e-6, s.host, s.ranges)
            self._scans[i] = s
            self._forget_before(i - self.max_pending + 1)   # what the core dropped as backlog
        self.stats.cpu_s += time.thread_time() - t_cpu
        self._drain()

    def _forget_before(self, first: int) -> None:
        """Drops the records of scans older than id `first` (ids only grow, and the dict
        keeps insertion order: they are at its front)."""
        while self._scans:
            k = next(iter(self._scans))
            if k >= first:
                return
            del self._scans[k]

    def _drain(self) -> None:
        t_cpu = time.thread_time()
        try:
            with self._lock:
                sync = self._sync
                if sync is None:
                    return
                out = sync.drain(self.clock(), project=self.on_ready is None)
                self.stats.refits = sync.refits
                if out is None:
                    self.stats.dropped_no_pose = sync.dropped_no_pose
                    return
                ids, t_first, p0, p1, cloud = out
                scans = [self._scans.pop(int(i)) for i in ids]
                self._forget_before(int(ids[0]))   # the core dropped older ones (no pose)
                self.stats.dropped_no_pose = sync.dropped_no_pose
            if self.on_ready is not None:
                for j, s in enumerate(scans):
                    self.stats.scans += 1
                    self.on_ready(s, p0[j], p1[j], float(t_first[j]))
                return
            done = self.clock()
            self.stats.scans += len(scans)
            self.stats.points += 0 if cloud is None else len(cloud)
            self.stats.latency_s.extend(done - s.host for s in scans)
            if self.on_points is not None and cloud is not None:
                self.on_points(scans, cloud)
        finally:
            self.stats.cpu_s += time.thread_time() - t_cpu
