"""Thread-pool limits for the many small dense operations of the time simulations.

A maneuver does tens of thousands of matrix exponentials and products of ~50 x 50
matrices. Threaded BLAS makes each of them many times slower (measured on this 2-core
machine under load: ``expm`` of the 52-state ASAPP matrix 0.15 ms on one thread, 8 ms with
the default pool; a 2 s maneuver 2.0 s against 26 s), and the studies parallelise over
cases anyway. ``threadpoolctl`` (a small, well-kept library of the scikit-learn
maintainers) finds and limits every BLAS/OpenMP pool loaded in the process, whatever the
numpy/scipy build; hand-written ``ctypes`` calls would need to know each build's symbol
names.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["blas_threads"]


@contextlib.contextmanager
def blas_threads(count: int = 1) -> Iterator[None]:
    """Limit the BLAS thread pools to ``count`` threads inside the block (restored afterwards).

    >>> import numpy as np
    >>> with blas_threads(1):
    ...     float(np.linalg.norm(np.eye(3) @ np.ones(3)))
    1.7320508075688772
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=int(count), user_api="blas"):
        yield
