"""Trajectory playback: a clock thread, play/pause/scrub controls and the tool path.

The playback thread advances its own time at ``speed`` x wall time and hands the joint
positions at that time to the viewer at about 30 frames per second; the time slider both
shows the time and, dragged, seeks.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError
from armature.viz._samples import Samples

__all__ = ["Playback"]

_FPS = 30.0
# the time slider follows the playback at most this often [s]
_SLIDER_PERIOD = 0.5
_PATH_RGB = (0.95, 0.45, 0.10)
# the tool path line is drawn through at most this many points
_PATH_POINTS = 600


class Playback:
    """Plays samples on one robot of a viewer; returned by :meth:`Viewer.play`.

    Args:
        server: The viser server.
        samples: What to play.
        root: The robot's root node (the tool path goes under it, in the base frame).
        tool_positions: FK tool positions of the samples in the base frame [m], (N, 3).
        apply_q: Called with each frame's q, shape (dof,).
        speed: Playback speed (1 = real time), > 0.
        loop: Start again at the end.
        reach: The robot's length scale [m] (line thickness).
        flush: Called when the motion comes to rest (paused, sought, ended), to bring the
            panel up to date.
    """

    def __init__(
        self,
        server: Any,
        samples: Samples,
        root: str,
        tool_positions: NDArray[np.float64],
        apply_q: Callable[[NDArray[np.float64]], None],
        *,
        speed: float,
        loop: bool,
        reach: float,
        flush: Callable[[], None] = lambda: None,
    ) -> None:
        if not (np.isfinite(speed) and speed > 0):
            raise InputError("speed", f"must be a positive factor of real time, got {speed!r}")
        self.samples = samples
        self.speed = float(speed)
        self._apply_q = apply_q
        self._flush = flush
        self._lock = threading.Lock()
        self._time = 0.0
        self._playing = True
        self._stop = threading.Event()
        self._done = threading.Event()
        self._wake = threading.Event()
        self._scrubbing = threading.local()
        self._slider_time = -np.inf
        self.path = _add_path(server, f"{root}/tool_path", tool_positions, reach)
        dur = max(samples.duration, 1e-6)
        self.folder = server.gui.add_folder("Playback")
        with self.folder:
            self.button = server.gui.add_button("Pause")
            self.slider = server.gui.add_slider(
                "time [s]", min=0.0, max=dur, step=min(0.01, dur / 100), initial_value=0.0
            )
            self.loop_box = server.gui.add_checkbox("Loop", loop)
        self.button.on_click(self._clicked)
        self.slider.on_update(self._scrubbed)
        self._thread = threading.Thread(target=self._run, name="armature-viz-play", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Playback time [s] from the first sample."""
        return self._time

    @property
    def playing(self) -> bool:
        """True while the clock runs (not paused, not finished, not stopped)."""
        return self._playing and not self._done.is_set()

    @property
    def loop(self) -> bool:
        """Whether playback starts again at the end (the panel's Loop box)."""
        return bool(self.loop_box.value)

    def pause(self) -> None:
        """Stop the clock where it is."""
        self._playing = False
        self.button.label = "Play"
        self._flush()

    def resume(self) -> None:
        """Run the clock again (from the start if it had finished)."""
        with self._lock:
            if self._time >= self.samples.duration:
                self._time = 0.0
            self._playing = True
            if not self._stop.is_set():
                self._done.clear()
        self.button.label = "Pause"
        self._wake.set()

    def seek(self, t: float) -> None:
        """Show the motion at time t [s] (clipped to the samples' span)."""
        with self._lock:
            self._time = float(np.clip(t, 0.0, self.samples.duration))
        self._show(self._time)
        self._flush()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until playback ends (never, while looping); True when it has ended."""
        return self._done.wait(timeout)

    def stop(self) -> None:
        """End playback and remove its controls and tool path (once; later calls do nothing)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._wake.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        for h in (self.folder, self.path):
            try:
                h.remove()
            except Exception:  # the server may already be gone
                pass
        self._flush()  # the robot rests where the playback left it

    # ------------------------------------------------------------------ thread
    def _clicked(self, _event: Any) -> None:
        if self.playing:
            self.pause()
        else:
            self.resume()

    def _scrubbed(self, _event: Any) -> None:
        if getattr(self._scrubbing, "on", False):
            return
        self.pause()
        self.seek(float(self.slider.value))

    def _show(self, t: float, *, panel: bool = True) -> None:
        self._apply_q(self.samples.at(t))
        now = time.monotonic()
        # the time slider is a panel element: a few updates a second (see _viewer)
        if not panel and now - self._slider_time < _SLIDER_PERIOD:
            return
        self._slider_time = now
        self._scrubbing.on = True
        try:
            self.slider.value = round(t, 3)
        finally:
            self._scrubbing.on = False

    def _run(self) -> None:
        try:
            self._loop()
        except Exception:  # the viewer closed under the thread: playback is over
            pass
        self._done.set()

    def _loop(self) -> None:
        period = 1.0 / _FPS
        last = time.monotonic()
        self._show(0.0)
        while not self._stop.is_set():
            if not self._playing:
                self._wake.wait(period)
                self._wake.clear()
                last = time.monotonic()
                continue
            self._stop.wait(period)
            now = time.monotonic()
            with self._lock:
                self._time += (now - last) * self.speed
                last = now
                end = self.samples.duration
                if self._time >= end:
                    if self.loop:
                        self._time = self._time % end if end > 0 else 0.0
                    else:
                        self._time = end
                        self._playing = False
                t = self._time
            finished = not self._playing and t >= end
            self._show(t, panel=finished)
            if finished:
                self.button.label = "Play"
                self._flush()
                self._done.set()
            elif not self._playing:
                # paused while this frame was drawn: pause() may have flushed before it
                self._flush()


def _add_path(server: Any, name: str, points: NDArray[np.float64], reach: float) -> Any:
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[0] == 0:
        return server.scene.add_line_segments(
            name, points=np.zeros((0, 2, 3), np.float32), colors=_PATH_RGB, visible=False
        )
    if pts.shape[0] > _PATH_POINTS:
        idx = np.unique(np.linspace(0, pts.shape[0] - 1, _PATH_POINTS).round().astype(int))
        pts = pts[idx]
    if pts.shape[0] < 2:
        pts = np.vstack([pts, pts])
    segs = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
    return server.scene.add_line_segments(
        name, points=segs, colors=_PATH_RGB, thickness=0.004 * reach + 0.002
    )
