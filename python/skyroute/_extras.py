"""Optional dependencies: :func:`require` imports one or raises a one-line
:class:`skyroute.MissingExtraError` naming the extra that installs it.

The extras (``pyproject.toml``): ``plot`` (matplotlib, pillow), ``gis`` (rasterio,
osmium, pyogrio, pyproj, shapely), ``dask`` (dask.distributed), ``all``.

>>> require("json", "plot").__name__
'json'
>>> try:
...     require("no_such_module_xyz", "plot", "plots")
... except ImportError as e:
...     print(e)
plots: no_such_module_xyz is not installed: pip install 'skyroute[plot]'
"""

from __future__ import annotations

import importlib
from types import ModuleType

from skyroute.errors import MissingExtraError

__all__ = ["EXTRAS", "missing", "require"]

#: Each extra and the modules it brings (import names).
EXTRAS: dict[str, tuple[str, ...]] = {
    "plot": ("matplotlib", "PIL"),
    "gis": ("rasterio", "osmium", "pyogrio", "pyproj", "shapely"),
    "dask": ("dask", "distributed"),
    "bench": ("tcod", "tqdm"),
}


def missing(module: str, extra: str, what: str | None = None) -> MissingExtraError:
    """The error for ``module`` not being installed (``what`` needs it)."""
    top = module.split(".")[0]
    return MissingExtraError(
        f"{what or extra}: {top} is not installed: pip install 'skyroute[{extra}]'",
        extra=extra,
        module=top,
    )


def require(module: str, extra: str, what: str | None = None) -> ModuleType:
    """Imports ``module``; when it (or a module it needs) is missing, raises
    :class:`skyroute.MissingExtraError` naming ``extra``."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        raise missing(e.name or module, extra, what) from None
