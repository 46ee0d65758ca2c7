"""StrictAttributes: a misspelled public attribute is refused, with the valid names listed."""

from __future__ import annotations

import pytest

from armature._errors import InputError
from armature._frozen_attrs import StrictAttributes


class _Options(StrictAttributes, seal_after_init=True):
    limit = 3.0  # a class attribute is a known name

    def __init__(self) -> None:
        self.rate = 100.0
        self._cache = None

    @property
    def mode(self) -> str:
        return self._mode if hasattr(self, "_mode") else "joint"

    @mode.setter
    def mode(self, value: str) -> None:
        self._mode = value

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    def method(self) -> None:
        pass


class _More(_Options):
    def __init__(self) -> None:
        super().__init__()
        self.extra = 1  # a subclass's __init__ may add names after super().__init__()


class _Slotted(StrictAttributes):
    __slots__ = ("gain",)

    def __init__(self) -> None:
        self.gain = 1.0
        self._seal()


def test_known_names_assign_and_unknown_are_refused_with_the_valid_list():
    o = _Options()
    o.rate = 50.0
    o.mode = "cartesian"
    o.limit = 4.0
    o._private = 1  # private names are exempt
    assert (o.rate, o.mode, o.limit, o._private) == (50.0, "cartesian", 4.0, 1)
    with pytest.raises(InputError, match="rat") as exc:
        o.rat = 10.0
    assert exc.value.argument == "rat"
    assert "'limit', 'mode', 'rate'" in str(exc.value)
    assert "method" not in str(exc.value) and "period" not in str(exc.value)
    assert not hasattr(o, "rat")


def test_read_only_property_is_not_listed_and_stays_read_only():
    o = _Options()
    with pytest.raises(AttributeError):
        o.period = 2.0


def test_subclass_init_may_add_names_then_is_sealed():
    m = _More()
    m.extra = 2
    assert m.extra == 2
    with pytest.raises(InputError, match="'extra'"):
        m.extar = 3


def test_unsealed_until_seal_and_slots():
    s = _Slotted()
    s.gain = 2.0
    with pytest.raises(InputError, match="'gain'"):
        s.gian = 3.0
    s2 = _Slotted.__new__(_Slotted)
    s2.gain = 5.0  # not sealed yet: __init__ not run
    assert s2.gain == 5.0
