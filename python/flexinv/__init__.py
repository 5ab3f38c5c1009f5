"""flexinv: exact feedforward inversion for flexible arms (Python bindings).

The compiled core is :mod:`flexinv._flexinv`; every name is re-exported here.
C++ exceptions arrive as :class:`flexinv.Error` subclasses with the same messages.
"""

from ._flexinv import *  # noqa: F401,F403
from ._flexinv import __version__  # noqa: F401

from . import sweep  # noqa: F401  (the Dask robustness sweep)
