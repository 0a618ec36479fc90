"""The numerics core: one CasADi-to-SciPy bridge, one LU policy, one damped Newton
kernel and one pseudo-arclength path follower, used by every loop of the engine.

Nothing here knows about models, cases or the command line.
"""
from __future__ import annotations

TOLERANCE = 1e-10     # the scaled residual max|r_i / r_scale_i| every solve converges to by default

_BLAS_LIMITED = []


def xdg_home(var: str = "XDG_CACHE_HOME", fallback: str = ".cache"):
    """``$XDG_CACHE_HOME`` (or another XDG base folder) when it is an absolute path, else ``~/.cache``: the XDG
    base directory specification says a relative path there is invalid and to be ignored (one was used
    relative to the working folder, so each folder a command ran in got its own cache)."""
    import os
    from pathlib import Path

    value = os.environ.get(var, "").strip()
    return Path(value) if value and os.path.isabs(value) else Path.home() / fallback


def single_threaded_blas():
    """Limit BLAS/OpenMP to one thread in this process (idempotent).

    The engine's dense linear algebra is on small matrices (a few hundred
    unknowns), where a second BLAS thread on a shared machine costs far more
    in synchronisation than it gains: a 0.2 ms 162 x 162 solve took 30-90 ms
    with two OpenBLAS threads. Parallel studies parallelise over processes.
    Called by the command line before anything is imported and by
    :mod:`.linalg` when it loads (library use); ``SAMARA_NLP_BLAS_THREADS``
    set in the environment leaves the threads to the user.
    """
    if _BLAS_LIMITED:
        return
    import os

    # a BLAS loaded later (SciPy bundles its own OpenBLAS, loaded with scipy.linalg) reads these when it loads;
    # threadpoolctl below limits only the libraries already loaded
    if os.environ.get("SAMARA_NLP_BLAS_THREADS"):
        return
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    import sys

    if "numpy" not in sys.modules:   # no BLAS loaded yet: the variables suffice (threadpoolctl costs 0.01 s)
        _BLAS_LIMITED.append(None)
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # without threadpoolctl: the environment decides
        return
    _BLAS_LIMITED.append(threadpool_limits(limits=1))


__all__ = ["single_threaded_blas"]
