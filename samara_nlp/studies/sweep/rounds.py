"""Which point of a sweep is reached from which, so every row is on a named branch.

The points are the nodes of a neighbour graph: on a grid, the points one step apart in one swept
coordinate (same structure); over samples, each sample's nearest neighbours (symmetric), in the swept
parameters scaled by their ranges. The case's own equilibrium (one per structure) is an extra node,
joined to the points nearest it.

Points are reached in rounds. In round r, every point not yet reached that has a neighbour reached
before round r, not tried from yet, is followed (:func:`samara_nlp.solve.follow.follow`) from those
neighbours, nearest first, until one reaches it. A point beyond a fold is never reached from the
case's side; it stays unreached (``converged: false``, the reason saying where the branch stopped)
unless a neighbour on its own side is reached later, around the fold, which is the same branch.

Which parents a point gets depends only on the graph and on the outcomes of earlier rounds, never on
how many workers run a round or in which order its points finish: the rows are the same serial, in
processes, on Dask, and resumed.
"""
from __future__ import annotations

import numpy as np

MAX_PARENTS = 3       # neighbours a point is followed from in one round (nearest first)


def neighbour_graph(vals: np.ndarray, shape, pidx: list, sidx: list, span: np.ndarray) -> list:
    """Per point, its neighbours' indices (sorted)."""
    n = len(vals)
    nbrs = [set() for _ in range(n)]
    if n == 0:
        return []
    if shape is not None:
        grid = np.arange(n).reshape(shape)
        for axis in pidx:             # swept (non-structural) axes only
            a = np.moveaxis(grid, axis, 0)
            for lo, hi in zip(a[:-1].reshape(-1), a[1:].reshape(-1)):
                nbrs[int(lo)].add(int(hi))
                nbrs[int(hi)].add(int(lo))
        return [sorted(s) for s in nbrs]
    groups = {}
    for i in range(n):
        groups.setdefault(tuple(vals[i, sidx]), []).append(i)
    d = len(pidx)
    k = min(2 * d + 2, n - 1) if d else 0
    for ii in groups.values():
        ii = np.asarray(ii)
        if len(ii) < 2 or k == 0:
            continue
        u = vals[np.ix_(ii, pidx)] / span
        kk = min(k, len(ii) - 1)
        # a k-d tree (scipy's) for the nearest: all pairs cost 18 s at 15 000 samples and minutes at 100 000;
        # a few more than k are asked for, then ordered by (distance, index) as the pairwise sort did
        from scipy.spatial import cKDTree

        from ...numerics.interrupt import check as check_stop

        tree = cKDTree(u)
        m = min(kk + 5, len(ii))
        for start in range(0, len(ii), 4096):
            check_stop()
            stop = min(start + 4096, len(ii))
            dd, jj = tree.query(u[start:stop], k=m)
            dd, jj = dd.reshape(stop - start, m), jj.reshape(stop - start, m)
            for a in range(start, stop):
                row_j, row_d = jj[a - start], dd[a - start] ** 2
                keep = row_j != a
                cand_j, cand_d = row_j[keep], row_d[keep]
                i = ii[a]
                for b in cand_j[np.lexsort((ii[cand_j], cand_d))][:kk]:
                    nbrs[int(i)].add(int(ii[b]))
                    nbrs[int(ii[b])].add(int(i))
    return [sorted(s) for s in nbrs]


def anchor_links(vals, pidx, sidx, span, anchor_values, structure, shape) -> list:
    """The points of one structure the case's equilibrium is joined to: the 2^d nearest on a grid
    (its cell), d + 1 over samples (d swept parameters), nearest first."""
    same = [i for i in range(len(vals)) if tuple(vals[i, sidx]) == tuple(structure)]
    if not same:
        return []
    d = len(pidx)
    k = (2 ** min(d, 3)) if shape is not None else d + 1
    u = vals[np.ix_(same, pidx)] / span if d else np.zeros((len(same), 0))
    a = np.asarray(anchor_values, float) / span if d else np.zeros(0)
    dist = np.sum((u - a) ** 2, axis=1)
    order = np.lexsort((np.asarray(same), dist))
    return [int(same[j]) for j in order[:max(1, k)]]


def next_round(unreached, reached: dict, nbrs: list, tried: dict, dist, among=None) -> list:
    """The attempts of a round: ``[(point, [parent, ...])]``, points ascending, parents nearest first.

    ``reached``: node -> state, as at the start of the round; ``tried[point]``: parents tried before;
    ``dist(point, parent)``: the scaled distance; ``among``: the unreached points next to a reached one
    (the others have no parent to try: leaving them out changes nothing, and scanning every unreached point
    each round cost O(n^2) over a chain of 15 000 samples)."""
    out = []
    for i in sorted(unreached if among is None else (among & unreached)):
        cands = [j for j in nbrs[i] if j in reached and j not in tried.get(i, ())]
        if cands:
            cands.sort(key=lambda j: (dist(i, j), j))
            out.append((i, cands[:MAX_PARENTS]))
    return out


__all__ = ["neighbour_graph", "anchor_links", "next_round", "MAX_PARENTS"]
