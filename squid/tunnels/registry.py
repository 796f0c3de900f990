"""The tunnel-class registry: class name -> ``Profile`` subclass, in the paper's order.

A class's index (course labels, the env's ``tunnel_class`` observation, course seeds) is its place here, so
the paper's four keep 0..3 (the paper's c is index + 1) and a new class is appended. Adding a class is one
module in ``squid/tunnels/classes/`` (its ``Profile`` subclass: geometry, ``table_i``, ``table_ii``, hooks) and
one ``register`` line at the bottom of this file; docs/TUNNELS.md ("Adding a tunnel class") gives the rest.

``TUNNEL_CLASSES`` and the per-class tables (``DIFFICULTY_MAX``, ``TABLE_II``, ...) are live read-only views of
the registry, so modules that imported them see a class registered later (a test's toy class) too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import is_dataclass

from .classes.circle import CircleProfile
from .classes.gap import GapProfile
from .classes.half_circle import HalfCircleProfile
from .classes.triangle import TriangleProfile
from .profiles import BANDS, Profile

_REGISTRY: dict[str, type[Profile]] = {}


def register(profile_type: type[Profile]) -> type[Profile]:
    """Add a tunnel class (a ``Profile`` dataclass) after the registered ones; return it.

    Raises ValueError naming what is missing: a name that is no identifier or already taken by another type,
    Table I or Table II rows that are empty, lack a band, or lack the main parameter.
    """
    if not (isinstance(profile_type, type) and issubclass(profile_type, Profile) and is_dataclass(profile_type)):
        raise ValueError(f"{profile_type!r} is not a Profile dataclass")
    name = profile_type.tunnel_class
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"{profile_type.__name__}.tunnel_class={name!r} must be an identifier (it names tasks "
                         "squid_<name> and log folders)")
    if _REGISTRY.get(name, profile_type) is not profile_type:
        raise ValueError(f"tunnel_class={name!r} is already registered by {_REGISTRY[name].__name__}")
    if not profile_type.table_i or sorted(profile_type.table_ii) != sorted(BANDS):
        raise ValueError(f"{profile_type.__name__} needs table_i (parameter -> (value at d = 0, slope)) and table_ii "
                         f"rows for the bands {', '.join(BANDS)}")
    main = profile_type.main_parameter()
    missing = [band for band in BANDS if main not in profile_type.table_ii[band]]
    if missing or profile_type.table_i[main][1] == 0 or not profile_type.d_max() > 0:
        raise ValueError(f"{profile_type.__name__}: the main parameter {main!r} needs a nonzero Table I slope, a range "
                         f"in every band (missing: {missing}) and a positive d_max")
    _REGISTRY[name] = profile_type
    return profile_type


def unregister(name: str) -> None:
    """Remove a registered class (tests that register a toy class put the registry back with it)."""
    del _REGISTRY[check_tunnel_class(name)]


def check_tunnel_class(tunnel_class: str) -> str:
    """Return ``tunnel_class`` if registered, else raise ValueError listing the registered classes."""
    if tunnel_class not in _REGISTRY:
        raise ValueError(f"tunnel_class={tunnel_class!r} is unknown; allowed: {', '.join(_REGISTRY)}")
    return tunnel_class


def profile_type(tunnel_class: str) -> type[Profile]:
    """Return the ``Profile`` subclass of a registered class, or raise ValueError listing them."""
    return _REGISTRY[check_tunnel_class(tunnel_class)]


def make_profile(tunnel_class: str, **params) -> Profile:
    """Build the cross-section of ``tunnel_class`` from its parameters (metres, degrees)."""
    return profile_type(tunnel_class)(**params)


class ClassNames(Sequence):
    """The registered class names in registry order: a live tuple (compares equal to a tuple of the same names)."""

    def __getitem__(self, index):
        return tuple(_REGISTRY)[index]

    def __len__(self) -> int:
        return len(_REGISTRY)

    def __eq__(self, other) -> bool:
        return tuple(self) == (tuple(other) if isinstance(other, ClassNames) else other)

    __hash__ = None  # it changes with the registry

    def __add__(self, other: tuple) -> tuple:
        return tuple(self) + tuple(other)

    def __radd__(self, other: tuple) -> tuple:
        return tuple(other) + tuple(self)

    def __repr__(self) -> str:
        return repr(tuple(self))

    def __reduce__(self):
        return tuple, (tuple(self),)  # pickles (spawned workers, saved configs) as the names at that time


class ByClass(Mapping):
    """A read-only, live mapping class name -> ``value(profile type)`` over the registry."""

    def __init__(self, value):
        self._value = value

    def __getitem__(self, tunnel_class: str):
        return self._value(_REGISTRY[tunnel_class])

    def __iter__(self):
        return iter(tuple(_REGISTRY))

    def __len__(self) -> int:
        return len(_REGISTRY)

    def __repr__(self) -> str:
        return repr(dict(self))


TUNNEL_CLASSES = ClassNames()
PROFILE_TYPES = ByClass(lambda t: t)
DIFFICULTY_MAX = ByClass(lambda t: t.d_max())  # largest training difficulty per class (Table I scale)
TABLE_II = ByClass(lambda t: t.table_ii)  # band -> parameter -> (low, high) per class
MAIN_PARAMETER = ByClass(lambda t: t.main_parameter())  # the parameter that labels a block's difficulty

# The classes, in the paper's order: one line per class.
register(TriangleProfile)
register(CircleProfile)
register(HalfCircleProfile)
register(GapProfile)
