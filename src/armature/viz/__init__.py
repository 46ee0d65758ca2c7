"""Seeing the robot: a live web viewer (viser) and static pictures and pages.

* :class:`Viewer` — a local web page showing robots live: joint sliders, drag-to-solve IK
  with the other closed-form solutions as ghosts, trajectory playback with the tool path,
  live following of a running :class:`~armature.Controller`;
* :func:`render_png`, :func:`export_html` — a PNG without a browser, a self-contained page;
* :class:`Samples`, :func:`read_trajectory_json` — timed joint positions, and the JSON
  files ``armature plan --json`` writes.

Needs the ``viz`` extra (``pip install 'armature[viz]'``): viser, trimesh, matplotlib.
Importing this package does not import them; using a part that needs one does, and says
which extra to install when it is missing.
"""

from __future__ import annotations

from armature.viz._export import export_html, render_png
from armature.viz._follow import Follower
from armature.viz._playback import Playback
from armature.viz._samples import Samples, read_trajectory_json
from armature.viz._viewer import Viewer

__all__ = [
    "Follower",
    "Playback",
    "Samples",
    "Viewer",
    "export_html",
    "read_trajectory_json",
    "render_png",
]
