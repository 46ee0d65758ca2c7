"""The work directory of a resumable run: one small file per finished chunk.

Files live in ``<workdir>/<digest[:16]>/`` (the digest of the run's spec, robot and
version, so a changed parameter set never mixes results with an older run's), one
``<chunk>.npy`` per chunk, each written to a temporary name and renamed into place, so a
file is either whole or absent, even when the process is killed mid-write.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError

__all__ = ["Parts"]


class Parts:
    """The finished chunks of one run on disk.

    Args:
        workdir: The work directory (created when missing).
        digest: The run's digest (:meth:`RunSpec.digest`).
        row_bytes: Bytes of one voxel's packed bits, ceil(K / 8).
        meta: What the run is, written once to ``meta.json`` for a person reading the folder.

    Raises:
        InputError: ``workdir`` exists and is not a folder.
    """

    def __init__(self, workdir: str | Path, digest: str, row_bytes: int, meta: dict) -> None:
        root = Path(workdir)
        if root.exists() and not root.is_dir():
            raise InputError("workdir", f"{root} exists and is not a folder")
        self.dir = root / digest[:16]
        self.dir.mkdir(parents=True, exist_ok=True)
        self.row_bytes = row_bytes
        info = self.dir / "meta.json"
        if not info.exists():
            self._atomic(info, json.dumps({"digest": digest, **meta}, indent=1).encode())

    def path(self, chunk: int) -> Path:
        """The file of one chunk."""
        return self.dir / f"{chunk:07d}.npy"

    def load(self, chunk: int, n_voxels: int) -> NDArray[np.uint8] | None:
        """A finished chunk's packed bits, or None when absent or unreadable (recomputed)."""
        p = self.path(chunk)
        if not p.is_file():
            return None
        try:
            a = np.load(p, allow_pickle=False)
        except (OSError, ValueError, EOFError):
            return None
        if a.dtype != np.uint8 or a.shape != (n_voxels, self.row_bytes):
            return None
        return a

    def save(self, chunk: int, bits: NDArray[np.uint8]) -> None:
        """Write a finished chunk (atomically: a temporary file renamed into place)."""
        tmp = self.path(chunk).with_suffix(f".{os.getpid()}.tmp")
        with open(tmp, "wb") as f:
            np.save(f, np.ascontiguousarray(bits, dtype=np.uint8), allow_pickle=False)
        os.replace(tmp, self.path(chunk))

    def _atomic(self, path: Path, data: bytes) -> None:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
