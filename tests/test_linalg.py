"""The engine's one LU policy (numerics/linalg.py): solves, the determinant's sign and size (continuation's
branch-point test), and singular or non-finite matrices, dense and sparse, against NumPy's dense LAPACK."""
import numpy as np
import pytest
import scipy.sparse as sp

from samara_nlp.numerics import linalg


def _matrix(n, seed, negative):
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=8.0 / n, random_state=rng, format="csc") + sp.diags(rng.uniform(1, 2, n) * 4)
    A = A.tocsc()
    if negative:                      # one column flipped: the determinant changes sign
        A = A @ sp.diags(np.r_[-1.0, np.ones(n - 1)])
    return sp.csc_matrix(A)


@pytest.mark.parametrize("n", [50, 400])
@pytest.mark.parametrize("negative", [False, True])
def test_factors_solve_and_give_the_determinant(n, negative):
    A = _matrix(n, n, negative)
    sign, logdet = np.linalg.slogdet(A.toarray())
    b = np.arange(1.0, n + 1)
    x_ref = np.linalg.solve(A.toarray(), b)
    lus = [linalg.lu(A)]
    if n > linalg.DENSE_LIMIT:
        pat = A.tocsc()
        pat.sort_indices()
        row, colind = pat.indices, pat.indptr
        lus.append(linalg.SparseFactory(A.shape, row, colind).factor(pat.data))
    for lu in lus:
        assert lu.sparse == (n > linalg.DENSE_LIMIT)
        assert not lu.singular
        assert lu.sign == sign
        assert lu.logabsdet == pytest.approx(logdet, rel=1e-12)
        np.testing.assert_allclose(lu.solve(b), x_ref, rtol=1e-10)
        np.testing.assert_allclose(lu.solve(b, trans=True), np.linalg.solve(A.toarray().T, b), rtol=1e-10)


@pytest.mark.parametrize("n", [300, 2000])
def test_the_factorys_order_is_superlus_minimum_degree(n):
    """The fill-reducing order of a pattern comes from an incomplete factorisation that drops everything:
    the same permutation as the complete factorisation's (minimum degree on A + A^T, postordered), also
    with a dense border row and column."""
    import scipy.sparse.linalg as spla

    A = _matrix(n, 3 * n, False).tolil()
    A[n - 1, :] = 1.0
    A[:, n - 2] = 1.0
    A = A.tocsc()
    A.sort_indices()
    f = linalg.SparseFactory(A.shape, A.indices, A.indptr)
    S = (A != 0).astype(float)
    S = (S + S.T + sp.eye(n) * (n + 1.0)).tocsc()
    full = spla.splu(S, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True)).perm_c
    np.testing.assert_array_equal(f.q, np.argsort(full))


@pytest.mark.parametrize("n", [50, 400])
@pytest.mark.parametrize("how", ["zero column", "not finite"])
def test_singular_or_not_finite_matrices_are_reported_singular(n, how):
    A = _matrix(n, 7, False).tolil()
    if how == "zero column":
        A[:, 3] = 0.0
    else:
        A[5, 5] = np.nan
    A = A.tocsc()
    lu = linalg.lu(A)
    assert lu.singular
    assert lu.sign == 0.0 and lu.logabsdet == -np.inf
    with pytest.raises(np.linalg.LinAlgError):
        lu.solve(np.ones(n))


@pytest.mark.parametrize("n", [8, 20])
def test_a_small_pivot_that_grows_the_factors_is_refactorised_at_the_safe_threshold(n, monkeypatch):
    """Diagonal 1e-5 (above the 1e-6 threshold, so kept as pivots), -1 below, 1 in the last column: without
    row exchanges the factors grow by (1 + 1e5)^n and the refined solve is wrong (relative residual 0.18 at
    n = 8, 2e48 at 20); the backward-error test refactorises at SAFE_PIVOT_THRESHOLD and the solve is right."""
    from samara_nlp.numerics import linalg

    A = np.tril(-np.ones((n, n)), -1) + 1e-5 * np.eye(n)
    A[:, -1] = 1.0
    b = np.random.default_rng(n).standard_normal(n)
    want = np.linalg.solve(A, b)
    before = linalg.factorizations()["sparse"]
    lu = linalg.SparseLU(sp.csc_matrix(A), ordered=True)
    x = lu.solve(b)
    assert lu.threshold == linalg.SAFE_PIVOT_THRESHOLD
    assert linalg.factorizations()["sparse"] - before == 2
    sign, logdet = np.linalg.slogdet(A)
    assert lu.sign == sign and lu.logabsdet == pytest.approx(logdet, rel=1e-10)    # from the new factors
    np.testing.assert_allclose(x, want, rtol=1e-10, atol=0)
    np.testing.assert_allclose(lu.solve(b, trans=True), np.linalg.solve(A.T, b), rtol=1e-10, atol=0)
    first = linalg.SparseLU(sp.csc_matrix(A), ordered=True)     # the determinant asked before any solve
    assert first.sign == sign and first.logabsdet == pytest.approx(logdet, rel=1e-10)
    assert first.threshold == linalg.SAFE_PIVOT_THRESHOLD
    monkeypatch.setattr(linalg, "SAFE_PIVOT_THRESHOLD", linalg.PIVOT_THRESHOLD)     # no fallback: it fails
    bad = linalg.SparseLU(sp.csc_matrix(A), ordered=True).solve(b)
    assert np.linalg.norm(A @ bad - b) > 0.1 * np.linalg.norm(b)


def test_a_stable_factorisation_is_not_refactorised():
    """The decelerator-like case: pivots far from the threshold, one factorisation, the small threshold kept."""
    from samara_nlp.numerics import linalg

    n = 300
    A = sp.diags([np.ones(n - 1), np.full(n, 4.0), np.ones(n - 1)], [-1, 0, 1]).tocsc()
    before = linalg.factorizations()["sparse"]
    lu = linalg.SparseLU(A, ordered=True)
    x = lu.solve(np.ones(n))
    assert linalg.factorizations()["sparse"] - before == 1 and lu.threshold == linalg.PIVOT_THRESHOLD
    assert np.linalg.norm(A @ x - 1.0) < 1e-13 * np.sqrt(n)


class _CountingSolves:
    """A SuperLU object's stand-in that counts its triangular solves."""

    def __init__(self, lu):
        self.lu, self.n = lu, 0

    def solve(self, b, trans="N"):
        self.n += 1
        return self.lu.solve(b, trans=trans)

    def __getattr__(self, name):
        return getattr(self.lu, name)


def test_a_newton_direction_is_solved_without_the_refinement_step_but_still_checked():
    """``refine=False`` (the solve's Newton directions): one triangular solve where the refined solve of an
    ill-conditioned matrix takes two, the answer backward stable; a small pivot is still caught by the
    backward-error test and refactorised at the safe threshold."""
    n = 300
    rng = np.random.default_rng(5)
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = sp.csc_matrix(U @ np.diag(np.logspace(0, -10, n)) @ V.T)       # condition 1e10
    b = rng.standard_normal(n)

    def backward_error(x):
        return np.max(np.abs(A @ x - b)) / (abs(A).sum(axis=1).max() * np.max(np.abs(x)) + np.max(np.abs(b)))

    for refine, solves in ((True, 2), (False, 1)):
        lu = linalg.SparseLU(A, ordered=True, refine=refine)
        lu._lu = _CountingSolves(lu._lu)
        x = lu.solve(b)
        assert lu._lu.n == solves and lu.threshold == linalg.PIVOT_THRESHOLD
        assert backward_error(x) <= 1e-3 * linalg.BACKWARD_ERROR
    pat = A.tocsc()
    pat.sort_indices()
    lu = linalg.SparseFactory(A.shape, pat.indices, pat.indptr).factor(pat.data, refine=False)
    assert backward_error(lu.solve(b)) <= 1e-3 * linalg.BACKWARD_ERROR
    S = np.tril(-np.ones((8, 8)), -1) + 1e-5 * np.eye(8)
    S[:, -1] = 1.0
    c = np.random.default_rng(8).standard_normal(8)       # as in the refactorisation test above
    lu = linalg.SparseLU(sp.csc_matrix(S), ordered=True, refine=False)
    np.testing.assert_allclose(lu.solve(c), np.linalg.solve(S, c), rtol=1e-10)
    assert lu.threshold == linalg.SAFE_PIVOT_THRESHOLD


def _lifted_matrix(n, m, seed, small_local=False):
    """[A B; C D], D diagonal: m local unknowns, each coupled to a few of the n others (a lifted cord's)."""
    rng = np.random.default_rng(seed)
    A = _matrix(n, seed, False).tolil()
    B, C = sp.lil_matrix((n, m)), sp.lil_matrix((m, n))
    for i in range(m):
        js = rng.choice(n, 3, replace=False)
        B[js, i] = rng.standard_normal(3) * 1e3
        C[i, js] = rng.standard_normal(3)
    D = sp.diags(rng.uniform(1e-6 if small_local else 0.5, 2.0, m) * np.where(rng.random(m) < 0.3, -1, 1))
    return sp.bmat([[A, B], [C, D]], format="csc")


@pytest.mark.parametrize("n, m, small", [(300, 120, False), (300, 400, True)])
def test_condensed_factors_solve_and_give_the_determinant_of_the_whole_matrix(n, m, small):
    """The local unknowns eliminated (Schur complement) solve, transpose-solve and give det as the whole
    matrix's LU does, also where the local diagonal is tiny (a degenerate cord: its SuperLU pivots off it)."""
    M = _lifted_matrix(n, m, n + m, small)
    M.sort_indices()
    lu = linalg.CondensedFactory(M.shape, M.indices, M.indptr, m).factor(M.data)
    sign, logdet = np.linalg.slogdet(M.toarray())
    b = np.random.default_rng(1).standard_normal(n + m)
    Md = M.toarray()
    for trans, ref in ((False, Md), (True, Md.T)):
        x = lu.solve(b, trans=trans)
        assert np.max(np.abs(ref @ x - b)) < 1e-9 * np.max(np.abs(b)) * np.linalg.norm(ref, np.inf) * np.max(np.abs(x))
    B = np.random.default_rng(2).standard_normal((n + m, 3))
    np.testing.assert_allclose(Md @ lu.solve(B), B, atol=1e-8 * np.max(np.abs(B)) * np.linalg.norm(Md, np.inf))
    assert not lu.singular and lu.sign == sign
    assert lu.logabsdet == pytest.approx(logdet, rel=1e-10)


def test_condensed_factors_of_a_zero_local_pivot_are_singular_and_a_full_local_block_is_refused():
    M = _lifted_matrix(250, 30, 7).tolil()
    M[260, 260] = 0.0
    M = M.tocsc()
    M.sort_indices()
    with pytest.raises(ValueError, match="diagonal"):          # the zero is no longer in the pattern
        linalg.CondensedFactory(M.shape, M.indices, M.indptr, 30)
    M = _lifted_matrix(250, 30, 7).tocsc()
    M.sort_indices()
    data = M.data.copy()
    col = np.repeat(np.arange(M.shape[1]), np.diff(M.indptr))
    data[(M.indices == 260) & (col == 260)] = 0.0
    lu = linalg.CondensedFactory(M.shape, M.indices, M.indptr, 30).factor(data)
    assert lu.singular and lu.sign == 0.0
    with pytest.raises(np.linalg.LinAlgError):
        lu.solve(np.ones(M.shape[0]))
    L = _lifted_matrix(250, 30, 8).tolil()
    L[251, 252] = 1.0                                          # two local unknowns coupled
    L = L.tocsc()
    L.sort_indices()
    with pytest.raises(ValueError, match="not diagonal"):
        linalg.CondensedFactory(L.shape, L.indices, L.indptr, 30)


def test_one_factory_per_pattern():
    """A pattern's ordering is computed once for every caller (a lifted system's Schur complement has its
    model's Jacobian's pattern)."""
    A = _matrix(400, 3, False)
    A.sort_indices()
    f1 = linalg.factory_for(A.shape, A.indices, A.indptr)
    f2 = linalg.factory_for(A.shape, A.indices.astype(np.int64).copy(), A.indptr.copy())
    assert f1 is f2
    M = _lifted_matrix(400, 50, 3)
    M.sort_indices()
    c = linalg.factory_for(M.shape, M.indices, M.indptr, 50)
    assert isinstance(c, linalg.CondensedFactory)
    assert c is linalg.factory_for(M.shape, M.indices, M.indptr, 50)
