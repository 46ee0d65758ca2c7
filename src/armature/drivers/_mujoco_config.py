"""Settings of the MuJoCo driver: argument checks, per-joint gains, the config file's table.

A robot config file (TOML, see :mod:`armature.model._config`) may carry the driver's
defaults::

    [driver.mujoco]
    kp = [4500, 4500, 3500, 3500, 2000, 2000, 2000]   # or one number, or a table by joint
    kv = { "*" = 40.0, panda_joint7 = 20.0 }          # "*" fills the joints not named
    timestep = 0.001
    gravity_compensation = true
    friction_compensation = true                      # the URDF's damping and friction
    settle_tolerance = 1e-3
    settle_timeout = 5.0
    watchdog_timeout = 0.1
    bandwidth = 10.0                                  # [Hz] of the gains derived when kp is absent
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import ConfigError, InputError

if TYPE_CHECKING:
    from armature.model._robot import Robot

__all__ = [
    "GAIN_KEYS",
    "SCALAR_KEYS",
    "Gains",
    "check_values",
    "joint_values",
    "positive",
    "read_table",
]

Gains = float | Sequence[float] | Mapping[str, float] | None
SCALAR_KEYS = (
    "timestep",
    "settle_tolerance",
    "settle_timeout",
    "watchdog_timeout",
    "bandwidth",
)
GAIN_KEYS = ("kp", "kv")
_FLAG_KEYS = ("gravity_compensation", "friction_compensation")
_KEYS = (*GAIN_KEYS, *SCALAR_KEYS, *_FLAG_KEYS)
_MAX_BYTES = 1_000_000


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def positive(value: object, argument: str) -> float:
    """``value`` as a positive finite float, or an InputError naming ``argument``."""
    if not _is_number(value) or not math.isfinite(float(value)) or float(value) <= 0:  # type: ignore[arg-type]
        raise InputError(argument, f"expected a positive finite number, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def joint_values(value: Gains, robot: Robot, argument: str) -> NDArray[np.float64] | None:
    """Per-joint positive values (dof,) from one number, a sequence or a mapping by joint.

    A mapping names joints of ``robot.joint_names``; its ``"*"`` entry fills the others
    (without one, every joint must be named).

    Raises:
        InputError: Wrong length, an unknown or missing joint, a value not positive.
    """
    if value is None:
        return None
    names = robot.joint_names
    if _is_number(value):
        out = np.full(robot.dof, positive(value, argument))
    elif isinstance(value, Mapping):
        unknown = [k for k in value if k != "*" and k not in names]
        if unknown:
            raise InputError(argument, f"unknown joint(s) {unknown}; valid: {list(names)}")
        if "*" not in value and set(value) != set(names):
            missing = [n for n in names if n not in value]
            raise InputError(argument, f"no value for joint(s) {missing} (and no '*' entry)")
        out = np.array(
            [positive(value.get(n, value.get("*")), f"{argument}[{n!r}]") for n in names]
        )
    else:
        if isinstance(value, str | bytes):
            raise InputError(argument, f"expected a number, a sequence or a mapping, got {value!r}")
        try:
            items = list(value)  # type: ignore[arg-type]
        except TypeError:
            raise InputError(
                argument, f"expected a number, a sequence or a mapping, got {value!r}"
            ) from None
        if len(items) != robot.dof:
            raise InputError(
                argument, f"expected {robot.dof} values for {list(names)}, got {len(items)}"
            )
        out = np.array([positive(v, f"{argument}[{i}]") for i, v in enumerate(items)])
    return out


def check_values(value: Gains, argument: str) -> None:
    """Check what can be checked of per-joint values before the robot is known.

    Raises:
        InputError: A value that is not a positive finite number, or not a number, a
            sequence or a mapping at all.
    """
    if value is None or _is_number(value):
        if value is not None:
            positive(value, argument)
        return
    if isinstance(value, Mapping):
        for k, v in value.items():
            positive(v, f"{argument}[{k!r}]")
        return
    if isinstance(value, str | bytes):
        raise InputError(argument, f"expected a number, a sequence or a mapping, got {value!r}")
    try:
        items = list(value)  # type: ignore[arg-type]  # any iterable; numbers returned above
    except TypeError:
        raise InputError(
            argument, f"expected a number, a sequence or a mapping, got {value!r}"
        ) from None
    for i, v in enumerate(items):
        positive(v, f"{argument}[{i}]")


def read_table(path: str | Path) -> dict[str, Any]:
    """The ``[driver.mujoco]`` table of a robot config file (empty when it has none).

    Raises:
        ConfigError: The file cannot be read, is not TOML, or the table holds an unknown
            key or a value of the wrong type (names the file and the dotted key).
    """
    p = Path(path)
    file = str(p)
    try:
        if p.stat().st_size > _MAX_BYTES:
            raise ConfigError(f"file larger than {_MAX_BYTES} bytes", file=file)
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror or exc}", file=file) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"not valid TOML: {exc}", file=file) from None
    driver = data.get("driver", {})
    if not isinstance(driver, dict):
        raise ConfigError("expected a table", file=file, key="driver")
    table = driver.get("mujoco", {})
    if not isinstance(table, dict):
        raise ConfigError("expected a table", file=file, key="driver.mujoco")
    for k, v in table.items():
        key = f"driver.mujoco.{k}"
        if k not in _KEYS:
            raise ConfigError(f"unknown key; valid: {', '.join(_KEYS)}", file=file, key=key)
        if k in _FLAG_KEYS:
            if not isinstance(v, bool):
                raise ConfigError(f"expected true or false, got {v!r}", file=file, key=key)
        elif k in SCALAR_KEYS:
            if not _is_number(v) or not math.isfinite(v) or v <= 0:
                raise ConfigError(f"expected a positive number, got {v!r}", file=file, key=key)
        elif not (_is_number(v) or isinstance(v, list | dict)):
            raise ConfigError(
                f"expected a number, a list or a table by joint, got {v!r}", file=file, key=key
            )
    return dict(table)
