"""flexinv: exact feedforward inversion for flexible arms (Python bindings).

The compiled core is :mod:`flexinv._flexinv`; every name is re-exported here.
C++ exceptions arrive as :class:`flexinv.Error` subclasses with the same messages.
"""

import numpy as _np

from ._flexinv import *  # noqa: F401,F403
from ._flexinv import __version__  # noqa: F401
from . import _flexinv as _core

from . import sweep  # noqa: F401  (the Dask robustness sweep)


def forced_response(sys, times, u, x0=None, hold="foh"):
    """Exact response of ``sys`` to the samples ``u`` held linearly (``"foh"``, as
    ``scipy.signal.lsim``) or constant (``"zoh"``) between the sorted ``times``,
    from ``x(times[0]) = x0`` (None: zero state). ``u`` is ``(N,)`` for one input
    or ``(m, N)``; returns a :class:`ForcedResponse` (``x``: n × N, ``y``: p × N)."""
    u = _np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[None, :]
    x0 = _np.zeros(0) if x0 is None else _np.asarray(x0, dtype=float)
    return _core.forced_response(sys, _np.asarray(times, dtype=float), _np.asfortranarray(u), x0, hold)
