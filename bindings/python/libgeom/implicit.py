"""Expression functions that work on fields and on numbers alike.

``libgeom.sqrt(lg.x**2 + lg.y**2) - 1`` builds an :class:`libgeom.Expr`;
``libgeom.sqrt(np.array([4.0]))`` computes with numpy. A call builds an
expression when any argument is an ``Expr`` and falls back to numpy
otherwise, with the same semantics as the compiled evaluators:

- ``sqrt(a)`` and ``log(a)`` clip ``a`` at 0 (``sqrt(-1) = 0``, ``log(0) = -inf``);
- ``pow(a, c)`` takes a constant exponent; a non-integer ``c`` clips ``a`` at 0;
- ``min``/``max`` take two or more arguments (balanced trees for fields);
- ``select(c, a, b)`` is ``a`` where ``c < 0``, else ``b``;
- ``clamp(a, lo, hi)`` is ``min(max(a, lo), hi)``.

Noise (``noise``, ``turbulence``, ``fbm``) takes a point in three forms:
no argument (the coordinates x, y, z: an ``Expr``), three fields or numbers
``noise(px, py, pz)`` (an ``Expr`` when any is one, else numpy broadcasting),
or an ``(n, 3)`` array of points (numpy values). ``kind`` is ``"gradient"``
(improved Perlin noise, the default) or ``"value"`` (lattice value noise);
the lattice repeats every 64 units and ``seed`` picks the lattice.
"""

from __future__ import annotations

import math

import numpy as np

from libgeom import _core

_e = _core._expr
Expr = _core.Expr

__all__ = [
    "abs",
    "atan2",
    "clamp",
    "cos",
    "exp",
    "fbm",
    "noise",
    "noise_gradient",
    "turbulence",
    "log",
    "max",
    "min",
    "pow",
    "select",
    "sin",
    "sqrt",
    "square",
]


def _any_expr(*args) -> bool:
    return any(isinstance(a, Expr) for a in args)


def _balanced(fn, terms):
    if len(terms) == 1:
        return terms[0]
    half = len(terms) // 2
    return fn(_balanced(fn, terms[:half]), _balanced(fn, terms[half:]))


def min(a, b, *more):  # mirrors the C++ name (shadows the builtin inside libgeom only)
    """Smallest of the arguments (ties: the first)."""
    terms = (a, b, *more)
    if _any_expr(*terms):
        return _balanced(_e.min, list(terms))
    return _balanced(np.minimum, [np.asarray(t, dtype=float) for t in terms])


def max(a, b, *more):
    """Largest of the arguments (ties: the first)."""
    terms = (a, b, *more)
    if _any_expr(*terms):
        return _balanced(_e.max, list(terms))
    return _balanced(np.maximum, [np.asarray(t, dtype=float) for t in terms])


def abs(a):
    """|a|."""
    return _e.abs(a) if isinstance(a, Expr) else np.abs(a)


def square(a):
    """a²."""
    return _e.square(a) if isinstance(a, Expr) else np.square(a)


def sqrt(a):
    """√max(a, 0)."""
    return _e.sqrt(a) if isinstance(a, Expr) else np.sqrt(np.maximum(a, 0.0))


def exp(a):
    """eᵃ."""
    return _e.exp(a) if isinstance(a, Expr) else np.exp(a)


def log(a):
    """log(max(a, 0)); −inf at and below 0."""
    if isinstance(a, Expr):
        return _e.log(a)
    with np.errstate(divide="ignore"):
        return np.log(np.maximum(a, 0.0))


def sin(a):
    """sin a."""
    return _e.sin(a) if isinstance(a, Expr) else np.sin(a)


def cos(a):
    """cos a."""
    return _e.cos(a) if isinstance(a, Expr) else np.cos(a)


def atan2(y, x):
    """atan2(y, x) in [−π, π]."""
    return _e.atan2(y, x) if _any_expr(y, x) else np.arctan2(y, x)


def pow(a, c):
    """a^c for a constant c; a non-integer c clips a at 0."""
    if isinstance(c, Expr):
        if not c.is_constant:
            raise TypeError("pow: the exponent must be a number (a constant), not a field")
        c = c.value
    c = float(c)
    if isinstance(a, Expr):
        return _e.pow(a, c)
    a = np.asarray(a, dtype=float)
    if c == math.floor(c):
        with np.errstate(divide="ignore"):
            return np.power(a, c)
    return np.power(np.maximum(a, 0.0), c)


def clamp(a, lo, hi):
    """min(max(a, lo), hi); needs lo <= hi."""
    if isinstance(a, Expr):
        return _e.clamp(a, float(lo), float(hi))
    if not lo <= hi:
        raise ValueError(f"clamp: needs lo <= hi, got lo={lo} > hi={hi}")
    return np.minimum(np.maximum(a, lo), hi)


def select(c, a, b):
    """a where c < 0, else b."""
    if _any_expr(c, a, b):
        return _e.select(c, a, b)
    return np.where(np.asarray(c) < 0, a, b)


def _noise_call(name, args, mode, kind, seed, octaves=1, lacunarity=2.0, gain=0.5):
    if len(args) == 0:
        args = (_core.x, _core.y, _core.z)
    if len(args) == 3:
        if _any_expr(*args):
            if mode == 0:
                return _e.noise(*args, kind=kind, seed=seed)
            if mode == 1:
                return _e.turbulence(*args, octaves=octaves, kind=kind, seed=seed)
            return _e.fbm(*args, octaves=octaves, lacunarity=lacunarity, gain=gain, kind=kind, seed=seed)
        xs, ys, zs = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
        pts = np.stack([xs.ravel(), ys.ravel(), zs.ravel()], axis=1)
        out = _e.noise_points(pts, mode, octaves, lacunarity, gain, kind, seed)
        return out.reshape(xs.shape) if xs.shape else float(out[0])
    if len(args) == 1:
        return _e.noise_points(args[0], mode, octaves, lacunarity, gain, kind, seed)
    raise TypeError(f"{name}: expects no argument, one (n, 3) array of points, or three coordinates; "
                    f"got {len(args)} arguments")


def noise(*p, kind: str = "gradient", seed: int = 0):
    """Lattice noise: in [-1, 1] (value) or [-PERLIN_BOUND, PERLIN_BOUND] (gradient)."""
    return _noise_call("noise", p, 0, kind, seed)


def turbulence(*p, octaves: int = 4, kind: str = "gradient", seed: int = 0):
    """Perlin's turbulence: sum over k < octaves of |noise(2^k p)| / 2^k."""
    return _noise_call("turbulence", p, 1, kind, seed, octaves)


def fbm(*p, octaves: int = 4, lacunarity: float = 2.0, gain: float = 0.5, kind: str = "gradient",
        seed: int = 0):
    """Fractional Brownian motion: sum over k < octaves of gain^k noise(lacunarity^k p)."""
    return _noise_call("fbm", p, 2, kind, seed, octaves, lacunarity, gain)


def noise_gradient(points, kind: str = "gradient", seed: int = 0):
    """Noise values (n,) and exact gradients (n, 3) at an (n, 3) array of points."""
    return _e.noise_points(points, 0, kind=kind, seed=seed, gradients=True)
