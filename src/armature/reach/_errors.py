"""The reachability maps' errors, both :class:`armature.ArmatureError`.

The tree::

    ArmatureError
    ├── ClusterError        a Dask scheduler that does not answer, a missing dask extra
    └── MapFileError        a map file that is missing, corrupt or not a map
"""

from __future__ import annotations

from armature._errors import ArmatureError

__all__ = ["ClusterError", "MapFileError"]


class ClusterError(ArmatureError):
    """The Dask cluster of a reachability run cannot be used.

    Attributes:
        address: The scheduler address, or ``None`` (a local cluster, a missing extra).
        reason: What went wrong.
    """

    def __init__(self, address: str | None, reason: str) -> None:
        self.address = address
        self.reason = reason
        where = f"Dask scheduler {address}" if address is not None else "Dask"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (ClusterError, (self.address, self.reason))


class MapFileError(ArmatureError):
    """A reachability map file cannot be read.

    Attributes:
        file: The file.
        reason: What is wrong with it.
    """

    def __init__(self, file: str, reason: str) -> None:
        self.file = file
        self.reason = reason
        super().__init__(f"{file}: {reason}")

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (MapFileError, (self.file, self.reason))
