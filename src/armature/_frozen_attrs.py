"""Refuse misspelled attributes on objects users configure by assignment.

``viewer.bacground = "white"`` on a plain class silently makes a new attribute and changes
nothing. :class:`StrictAttributes` refuses it: after ``__init__`` has run, assigning a name
that the instance does not already have (and that no class in its MRO declares as a
property, slot or class attribute) raises :class:`~armature._errors.InputError` listing the
valid public attributes::

    class Options(StrictAttributes):
        def __init__(self) -> None:
            self.rate = 100.0
            self._seal()            # from here on, only known names can be set

    o = Options()
    o.rate = 50.0                   # fine
    o.rat = 50.0                    # InputError: rat: no such attribute ... valid: 'rate'

Names are accepted while the instance is unsealed, so ``__init__`` (and a subclass's) may
create whatever it needs; sealing is explicit (:meth:`StrictAttributes._seal`) or automatic
at the end of ``__init__`` when the class is declared with ``seal_after_init=True``::

    class Options(StrictAttributes, seal_after_init=True):
        def __init__(self) -> None:
            self.rate = 100.0

Private names (a leading underscore) are exempt, so implementation code may cache on the
instance without declaring everything; the guard is for users' spelling, not a type system.
Reading is untouched; deleting is not guarded.
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar

from armature._errors import InputError

__all__ = ["StrictAttributes"]


class StrictAttributes:
    """Mixin: once sealed, ``obj.name = value`` is refused unless ``name`` is known.

    A name is known when the instance already has it (set in ``__init__``), or a class in
    the MRO defines it (a property with a setter, a slot, a class attribute), or it is
    private (starts with ``_``). Works with ``__slots__`` classes too (the seal flag then
    needs a ``"_strict_sealed"`` slot, which this mixin declares).
    """

    __slots__ = ("_strict_sealed",)

    _strict_seal_after_init: ClassVar[bool] = False

    def __init_subclass__(cls, seal_after_init: bool | None = None, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if seal_after_init is not None:
            cls._strict_seal_after_init = seal_after_init
        if cls._strict_seal_after_init and "__init__" in cls.__dict__:
            init = cls.__dict__["__init__"]

            @functools.wraps(init)
            def __init__(self: StrictAttributes, *args: Any, **kw: Any) -> None:
                init(self, *args, **kw)
                # only the outermost class's __init__ seals: a subclass's __init__ that
                # calls super().__init__() first may still add its own attributes
                if type(self).__init__ is __init__:
                    self._seal()

            cls.__init__ = __init__  # type: ignore[method-assign,assignment]

    def _seal(self) -> None:
        """From now on, refuse assignments to unknown public names."""
        object.__setattr__(self, "_strict_sealed", True)

    def _unseal(self) -> None:
        """Accept any name again (for a subclass that must add one after sealing)."""
        object.__setattr__(self, "_strict_sealed", False)

    def __setattr__(self, name: str, value: Any) -> None:
        if (
            not name.startswith("_")
            and getattr(self, "_strict_sealed", False)
            and not _known(self, name)
        ):
            valid = _public_attributes(self)
            shown = ", ".join(repr(v) for v in valid) or "(none)"
            raise InputError(
                name,
                f"{type(self).__name__} has no attribute {name!r} (a misspelling?); valid: {shown}",
            )
        object.__setattr__(self, name, value)

    def _strict_valid_attributes(self) -> list[str]:
        """The public names assignment accepts, sorted (what the error lists)."""
        return _public_attributes(self)


def _known(obj: object, name: str) -> bool:
    d = getattr(obj, "__dict__", None)
    if d is not None and name in d:
        return True
    return any(name in klass.__dict__ for klass in type(obj).__mro__)


def _settable(klass_attr: object) -> bool:
    if isinstance(klass_attr, property):
        return klass_attr.fset is not None
    if callable(klass_attr) or isinstance(klass_attr, (classmethod, staticmethod)):
        return False
    return True


def _public_attributes(obj: object) -> list[str]:
    names: set[str] = set()
    d = getattr(obj, "__dict__", None)
    if d is not None:
        names.update(k for k in d if not k.startswith("_"))
    for klass in type(obj).__mro__:
        if klass is object:
            continue
        for slot in klass.__dict__.get("__slots__", ()):
            if not slot.startswith("_"):
                names.add(slot)
        for k, v in klass.__dict__.items():
            if k.startswith("_") or k == "__slots__":
                continue
            if _settable(v):
                names.add(k)
    return sorted(names)
