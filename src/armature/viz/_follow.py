"""Live following of a running controller: a thread that reads each arm's measured q.

``Manipulator.q`` copies the controller's shared state block without a lock (a sequence
counter around the loop's writes; the reader retries, the writer never waits), so reading
it here at the viewer's rate cannot delay a cycle. Pushing the poses to the browser only
queues websocket messages. A controller that closes ends the thread quietly.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import ArmatureError, InputError

__all__ = ["Follower"]


class Follower:
    """Reads the arms' measured joint positions at up to ``fps`` and shows them.

    Returned by :meth:`Viewer.follow`.

    Args:
        arms: The manipulators to follow.
        names: The viewer's name for each arm's robot.
        apply_q: Called as ``apply_q(name, q)`` with each arm's q, shape (dof,).
        fps: Highest update rate [Hz], > 0.
        flush: Called as ``flush(name)`` when an arm is at rest, to bring the panel up to
            date after throttled frames.
    """

    def __init__(
        self,
        arms: Sequence[Any],
        names: Sequence[str],
        apply_q: Callable[[str, NDArray[np.float64]], None],
        fps: float,
        flush: Callable[[str], None] = lambda name: None,
    ) -> None:
        if not (np.isfinite(fps) and fps > 0):
            raise InputError("fps", f"must be a positive rate in Hz, got {fps!r}")
        self.arms = tuple(arms)
        self.names = tuple(names)
        self.period = 1.0 / float(fps)
        self._apply_q = apply_q
        self._flush = flush
        self._stop = threading.Event()
        #: Frames pushed so far (every arm once per frame).
        self.frames = 0
        #: Why following ended, once it has (``None`` while running or after ``stop()``).
        self.ended: str | None = None
        self._thread = threading.Thread(target=self._run, name="armature-viz-follow",
                                        daemon=True)  # fmt: skip
        self._thread.start()

    @property
    def running(self) -> bool:
        """True while the thread follows the arms."""
        return self._thread.is_alive()

    def stop(self) -> None:
        """Stop following (the robots stay where they were last shown)."""
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        last: list[NDArray[np.float64] | None] = [None] * len(self.arms)
        next_t = time.monotonic()
        while not self._stop.is_set():
            try:
                qs = [arm.q for arm in self.arms]
            except ArmatureError as exc:  # the controller closed: nothing left to follow
                self.ended = str(exc)
                return
            for k, (name, q) in enumerate(zip(self.names, qs, strict=True)):
                prev = last[k]
                # an arm at rest sends nothing: the browser has the pose already
                try:
                    if prev is None or not np.array_equal(prev, q):
                        self._apply_q(name, q)
                        last[k] = q
                    else:
                        self._flush(name)
                except Exception as exc:  # the viewer closed under us
                    self.ended = f"the viewer stopped: {exc}"
                    return
            self.frames += 1
            next_t += self.period
            delay = next_t - time.monotonic()
            if delay < 0:  # fell behind (a busy machine): skip, never catch up in a burst
                next_t = time.monotonic()
                delay = 0.0
            self._stop.wait(delay)
