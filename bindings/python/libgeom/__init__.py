"""libgeom: a geometric modeling kernel.

Exact curve and surface math, implicit solids with CSG, and watertight
meshes. Arrays go in and come out as numpy arrays: points are (n, 3) float64,
triangles (m, 3) integer indices.

Errors: invalid input raises ValueError, file problems OSError, everything
else libgeom.GeomError (cancellation: libgeom.Cancelled, a GeomError).
"""

from libgeom import _core
from libgeom._core import *  # noqa: F401,F403  (the compiled API)
if hasattr(_core, "_expr"):  # builds without the implicit module (LIBGEOM_MODULES) have no Expr
    from libgeom.implicit import *  # noqa: F401,F403,E402  (field functions on Exprs and numbers)

__version__ = _core.__version__

__all__ = [name for name in dir(_core) if not name.startswith("_")]
