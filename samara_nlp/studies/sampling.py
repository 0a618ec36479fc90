"""Latin-hypercube samples, the one design of every sampled study (sweeps, uncertainty, multistarts)."""
from __future__ import annotations

import numpy as np
import pandas as pd

OPTIMISE_LIMIT = 2000  # random-cd costs ~1 s per 1000 samples


def latin_hypercube(params, n: int, seed=None, *, optimise: bool = False) -> pd.DataFrame:
    """``n`` Latin-hypercube samples (``scipy.stats.qmc``), one column per parameter (SI).

    ``params``: ``{name: (lo, hi)}`` (uniform) or a list of objects with
    ``.name`` and ``.ppf(u)`` (any distribution, by inverse transform).
    ``optimise`` uses scipy's centred-discrepancy optimisation
    (``optimization="random-cd"``, up to :data:`OPTIMISE_LIMIT` samples): the
    random pairing of plain LHS columns leaves spurious correlations of order
    1/sqrt(n) that bias a sampled spread by several per cent; optimised, they
    are about 100 times smaller.
    """
    from scipy.stats import qmc     # 0.5 s of imports: only a sampled study needs it, not a grid sweep

    if int(n) < 1:
        raise ValueError("need at least one sample")
    if isinstance(params, dict):
        names = list(params)
        lo = np.array([float(params[k][0]) for k in names])
        hi = np.array([float(params[k][1]) for k in names])
        if np.any(~(lo < hi)):
            raise ValueError("each range needs low < high")
        ppf = [lambda u, a=a, b=b: a + u * (b - a) for a, b in zip(lo, hi)]
    else:
        names = [q.name for q in params]
        ppf = [q.ppf for q in params]
    opt = "random-cd" if optimise and int(n) <= OPTIMISE_LIMIT and len(names) > 1 else None
    rng = np.random.default_rng(seed) if not isinstance(seed, np.random.Generator) else seed
    try:
        lhs = qmc.LatinHypercube(d=len(names), rng=rng, optimization=opt)
    except TypeError:  # scipy < 1.15
        lhs = qmc.LatinHypercube(d=len(names), seed=rng, optimization=opt)
    u = lhs.random(int(n))
    return pd.DataFrame({k: f(u[:, j]) for j, (k, f) in enumerate(zip(names, ppf))})


__all__ = ["latin_hypercube", "OPTIMISE_LIMIT"]
