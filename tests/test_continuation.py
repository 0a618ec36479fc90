"""Continuation engine: normal forms with exact answers, the CSTR of AUTO's demo `ab`,
Bratu's fold under mesh refinement, deflation, fold curves and cusps."""
import casadi as ca
import numpy as np
import pytest

from samara_nlp.numerics.linalg import DENSE_LIMIT
from samara_nlp.continuation import (ContinuationError, deflate, deflated_continuation, switch_branch, trace,
                                     trace_fold)

LAMBDA_STAR = 3.513830719125162  # Bratu fold, continuous problem (e.g. Boyd 1986)

x = ca.SX.sym("x")
p = ca.SX.sym("p")
q = ca.SX.sym("q")


def scalar(expr, name="F"):
    return ca.Function(name, [x, p], [expr])


def assert_converged(F, branch, tol=1e-10):
    for xi, pi in zip(branch.x, branch.p):
        r = np.asarray(F(xi, pi)).ravel()
        assert np.max(np.abs(r)) <= tol, (pi, r)


def cstr():
    u = ca.SX.sym("u", 2)
    D = ca.SX.sym("D")
    E = ca.exp(u[1])
    return ca.Function("ab", [u, D], [ca.vertcat(-u[0] + D * (1 - u[0]) * E,
                                                 -u[1] + D * 14.0 * (1 - u[0]) * E - 2.0 * u[1])])


def cstr_exact_folds():
    # steady states: u1 = 3 u2 / 14, D(u2) = 3 u2 / ((14 - 3 u2) e^u2); dD/du2 = 0 <=> 3 u2^2 - 14 u2 + 14 = 0
    u2 = np.array([(14 - np.sqrt(28)) / 6, (14 + np.sqrt(28)) / 6])
    return 3 * u2 / ((14 - 3 * u2) * np.exp(u2)), u2


def bratu(N):
    h = 1.0 / (N + 1)
    u = ca.SX.sym("u", N)
    lam = ca.SX.sym("lam")
    up = ca.vertcat(u[1:], 0)
    um = ca.vertcat(0, u[:-1])
    return ca.Function("bratu", [u, lam], [um - 2 * u + up + h * h * lam * ca.exp(u)])


# ---------------------------------------------------------------- normal forms

def test_fold_normal_form_located_exactly_and_lands_on_bound():
    F = scalar(p + x ** 2)
    b = trace(F, [-1.0], -1.0, -2.0, 2.0, ds=0.05)
    assert [s.kind for s in b.special_points] == ["fold"]
    f = b.folds[0]
    assert f.located and abs(f.p) < 1e-10 and abs(f.x[0]) < 1e-8
    assert f.p_error_estimate < 1e-10
    assert abs(abs(f.null_vector[0]) - 1) < 1e-12
    # the branch turns and ends exactly on p_min, on the other half x = +sqrt(-p)
    assert b.stop_reason == "reached p_min"
    assert b.p[-1] == -2.0 and abs(b.x[-1, 0] - np.sqrt(2.0)) < 1e-10
    assert list(b.points["label"])[0] == "start" and b.points["label"].iloc[-1] == "bound"
    assert b.points.loc[f.index, "label"] == "fold"
    assert_converged(F, b)


def test_transcritical_branch_point_and_switch_to_x_equals_p():
    F = scalar(p * x - x ** 2)
    b = trace(F, [0.0], -1.0, -1.0, 1.0, ds=0.1)
    assert [s.kind for s in b.special_points] == ["branch_point"]
    bp = b.branch_points[0]
    assert bp.located and abs(bp.p) < 1e-10 and abs(bp.x[0]) < 1e-10
    for direction in (+1, -1):
        nb = switch_branch(F, bp, -1.0, 1.0, direction=direction, ds=0.05)
        assert np.max(np.abs(nb.x[:, 0] - nb.p)) < 1e-9  # the x = p branch, not x = 0
        assert np.sign(nb.p[-1]) == direction and abs(abs(nb.p[-1]) - 1.0) < 1e-14
        assert nb.points["label"].iloc[0] == "branch_point"
        a11, a12, a22 = nb.special_points[0].extra["abe_coefficients"]
        assert abs(a11) < 1e-12 and abs(abs(a12) - 1) < 1e-12 and abs(abs(a22) - 2) < 1e-12
        assert_converged(F, nb)


def test_pitchfork_switch_gives_both_square_root_branches():
    F = scalar(p * x - x ** 3)
    b = trace(F, [0.0], -1.0, -1.0, 1.0, ds=0.1, stability="eigenvalues")
    bp = b.branch_points[0]
    assert abs(bp.p) < 1e-10
    # trivial branch: stable for p < 0, unstable for p > 0
    st = b.points.set_index("p")["stable"]
    assert st[st.index < -0.05].all() and not st[st.index > 0.05].any()
    for direction, sign in ((+1, 1.0), (-1, -1.0)):
        nb = switch_branch(F, bp, -1.0, 1.0, direction=direction, ds=0.05, stability="eigenvalues")
        xs, ps = nb.x[1:, 0], nb.p[1:]
        assert np.all(np.sign(xs) == sign)
        assert np.max(np.abs(xs - sign * np.sqrt(ps))) < 1e-9
        assert nb.p[-1] == 1.0 and nb.points["stable"].iloc[1:].all()  # supercritical: stable
        assert nb.stop_reason == "reached p_max"


def test_circle_traced_all_the_way_round_with_two_folds():
    F = scalar(x ** 2 + p ** 2 - 1)
    b = trace(F, [1.0], 0.0, -2.0, 2.0, ds=0.1, ds_max=0.3)
    assert b.stop_reason == "closed loop"
    ps = sorted(s.p for s in b.folds)
    assert len(ps) == 2 and abs(ps[0] + 1) < 1e-10 and abs(ps[1] - 1) < 1e-10
    assert all(abs(s.x[0]) < 1e-8 for s in b.folds)
    assert b.x[:, 0].min() < -0.99 and b.x[:, 0].max() > 0.99
    assert np.max(np.abs(b.x[:, 0] ** 2 + b.p ** 2 - 1)) < 1e-10


def test_branch_point_of_crossing_lines_and_tangent_predictor():
    F = scalar(x ** 2 - p ** 2)
    for predictor in ("quadratic", "tangent"):
        b = trace(F, [1.0], -1.0, -1.0, 1.0, ds=0.1, predictor=predictor)
        assert len(b.branch_points) == 1 and abs(b.branch_points[0].p) < 1e-10
        assert np.max(np.abs(b.x[:, 0] + b.p)) < 1e-9  # stays on x = -p through the crossing
        nb = switch_branch(F, b.branch_points[0], -1.0, 1.0, ds=0.05)
        assert np.max(np.abs(nb.x[:, 0] - nb.p)) < 1e-9


def test_pitchfork_embedded_in_two_dimensions_with_stability():
    X = ca.SX.sym("X", 2)
    F = ca.Function("F", [X, p], [ca.vertcat(p * X[0] - X[0] * X[1], -X[1] + X[0] ** 2)])
    b = trace(F, [0.0, 0.0], -0.5, -0.5, 0.5, ds=0.07, stability="eigenvalues")
    assert len(b.branch_points) == 1 and abs(b.branch_points[0].p) < 1e-10
    nb = switch_branch(F, b.branch_points[0], -0.5, 0.5, ds=0.05, stability="eigenvalues")
    assert np.max(np.abs(nb.x[1:, 0] - np.sqrt(nb.p[1:]))) < 1e-9
    assert np.max(np.abs(nb.x[:, 1] - nb.p)) < 1e-9
    assert nb.points["stable"].iloc[1:].all() and (nb.points["n_unstable"].iloc[1:] == 0).all()


def test_switching_at_a_fold_is_refused():
    F = scalar(p + x ** 2)
    b = trace(F, [-1.0], -1.0, -2.0, 2.0, ds=0.05)
    fake = b.folds[0]
    with pytest.raises(ContinuationError):
        switch_branch(F, fake, -2.0, 2.0)


# ---------------------------------------------------------------- CSTR (AUTO demo ab)

def test_cstr_ab_folds_exact_and_stability():
    F = cstr()
    b = trace(F, [0.0, 0.0], 0.0, 0.0, 0.15, ds=0.01, ds_max=0.1, stability="eigenvalues")
    D_exact, u2_exact = cstr_exact_folds()
    got = [s.p for s in b.folds]
    assert len(got) == 2
    assert abs(got[0] - D_exact[0]) < 1e-12 and abs(got[1] - D_exact[1]) < 1e-12
    assert abs(b.folds[0].x[1] - u2_exact[0]) < 1e-8 and abs(b.folds[1].x[1] - u2_exact[1]) < 1e-8
    # AUTO-07p prints D = 0.105739 and 0.0889318 for the same problem
    assert round(got[0], 6) == 0.105739 and round(got[1], 7) == 0.0889318
    assert b.points["p"].iloc[-1] == 0.15 and b.stop_reason == "reached p_max"
    # the middle branch between the folds is a saddle (one real eigenvalue > 0)
    i0, i1 = b.folds[0].index, b.folds[1].index
    mid = b.points.iloc[i0 + 1:i1]
    assert len(mid) > 2 and (mid["n_unstable"] >= 1).all()
    assert b.points["stable"].iloc[:i0 - 1].all()
    assert_converged(F, b)


def test_scaling_does_not_move_the_folds():
    F = cstr()
    D_exact, _ = cstr_exact_folds()
    b = trace(F, [0.0, 0.0], 0.0, 0.0, 0.15, ds=0.01, ds_max=0.1, x_scale=[0.5, 5.0], r_scale=[2.0, 0.1])
    assert np.allclose([s.p for s in b.folds], D_exact, atol=1e-11, rtol=0)


def test_record_and_callable_stability_columns():
    F = cstr()
    b = trace(F, [0.0, 0.0], 0.0, 0.0, 0.05, ds=0.01, record=lambda x, p: {"u1_plus_u2": x[0] + x[1]},
              stability=lambda x, p: bool(x[1] < 1.0), x_names=["u1", "u2"])
    assert {"u1", "u2", "u1_plus_u2", "stable", "step", "ds", "corrector_iterations", "label"} <= set(b.points)
    assert np.allclose(b.points["u1_plus_u2"], b.points["u1"] + b.points["u2"])
    assert np.array_equal(b.points["stable"].to_numpy(), b.x[:, 1] < 1.0)


def test_start_failure_names_the_worst_residual():
    X = ca.SX.sym("X", 3)
    F = ca.Function("F", [X, p], [ca.vertcat(X[0] - 1, X[1] ** 2 + 1 + p, X[2] - 2)])
    with pytest.raises(ContinuationError, match=r"r\[1\]"):
        trace(F, [1.0, 0.0, 2.0], 0.0, -1.0, 1.0)


def test_end_of_branch_stops_with_reason_and_only_converged_points():
    F = scalar(x - ca.sqrt(p))  # ends at p = 0; r is NaN beyond
    b = trace(F, [1.0], 1.0, -1.0, 2.0, ds=0.05, ds_min=1e-6, direction=-1, max_steps=400)
    assert b.stop_reason.startswith("ds < ds_min")
    assert np.all(b.p >= 0) and b.p.min() < 1e-3
    assert_converged(F, b)


# ---------------------------------------------------------------- Bratu

def test_bratu_fold_converges_at_second_order_to_the_published_value():
    lam = {}
    for N in (20, 40, 80, 160, 320):
        b = trace(bratu(N), np.zeros(N), 0.0, 0.0, 4.0, ds=0.1, ds_max=1.0, max_steps=60)
        f = b.folds
        assert len(f) == 1 and f[0].located and f[0].p_error_estimate < 1e-10
        lam[N] = f[0].p
        assert b.stats["linear_solver"] == ("superlu" if N + 1 > DENSE_LIMIT else "lapack")
    err = {N: LAMBDA_STAR - v for N, v in lam.items()}
    assert all(e > 0 for e in err.values())  # the discrete fold lies below the continuous one
    for N in (20, 40, 80, 160):
        ratio = err[N] / err[2 * N]
        h_ratio = ((2 * N + 1) / (N + 1)) ** 2
        assert abs(ratio / h_ratio - 1) < 0.02, (N, ratio)
    r = (161 / 81) ** 2  # (h_80 / h_160)^2
    rich = (r * lam[160] - lam[80]) / (r - 1)  # Richardson extrapolation removes the h^2 term
    assert abs(rich - LAMBDA_STAR) < 2e-7
    assert err[160] < 8e-5


def test_bratu_large_sparse_fold():
    N = 1000
    b = trace(bratu(N), np.zeros(N), 0.0, 0.0, 4.0, ds=0.1, ds_max=1.0, max_steps=40,
              record=lambda u, lam: {"u_max": float(np.max(u))})
    assert b.stats["linear_solver"] == "superlu"
    assert not any(c.startswith("x") for c in b.points.columns)  # large state: indicators only
    f = b.folds[0]
    assert 0 < LAMBDA_STAR - f.p < 2e-6
    # u_max at the fold of the continuous problem is 1.186842...; O(h^2) close here
    assert abs(b.points.loc[f.index, "u_max"] - 1.1868421) < 1e-4


# ---------------------------------------------------------------- deflation

def test_deflation_finds_all_roots_of_a_quintic():
    F = scalar((x - 1) * (x - 2) * (x - 3) * (x + 1) * (x + 2))
    sols = deflate(F, [0.0], 0.0, max_solutions=10)
    got = np.sort(np.ravel(sols))
    assert np.allclose(got, [-2, -1, 1, 2, 3], atol=1e-10, rtol=0)
    assert [a["outcome"] for a in sols.attempts][:5] == ["new"] * 5
    for s in sols:
        assert abs(float(F(s, 0.0))) <= 1e-10


def test_deflation_finds_the_four_roots_of_a_polynomial_system():
    X = ca.SX.sym("X", 2)
    F = ca.Function("F", [X, p], [ca.vertcat(X[0] ** 2 - 1, X[1] ** 2 - 4 + p * X[0])])
    sols = deflate(F, [0.3, 0.4], 0.0, max_solutions=10, shift=0.1)
    got = sorted(map(tuple, np.round(np.array(sols), 9)))
    assert got == [(-1.0, -2.0), (-1.0, 2.0), (1.0, -2.0), (1.0, 2.0)]
    # known roots are deflated but not returned
    more = deflate(F, [0.3, 0.4], 0.0, known=[[1.0, 2.0], [-1.0, -2.0]], shift=0.1)
    assert sorted(map(tuple, np.round(np.array(more), 9))) == [(-1.0, 2.0), (1.0, -2.0)]


def test_deflation_rejects_duplicates_and_never_deflates_unconverged_iterates():
    F = scalar((x - 1) * (x + 3))
    # power 0 makes M constant (no deflation): Newton returns to the first root, which must be rejected
    sols = deflate(F, [0.9], 0.0, power=0)
    assert len(sols) == 1 and abs(sols[0][0] - 1) < 1e-12
    assert [a["outcome"] for a in sols.attempts] == ["new", "duplicate"]
    # no real roots: nothing converges and nothing is returned or deflated
    G = scalar(x ** 2 + 1)
    none = deflate(G, [0.3], 0.0)
    assert len(none) == 0 and [a["outcome"] for a in none.attempts] == ["not converged"]
    # too few iterations to converge from the first start: the second start still finds both roots, so
    # the unconverged first iterate was not deflated (it would have blocked nothing, but must not appear)
    H = scalar((x - 1) * (x + 3))
    sols = deflate(H, [1000.0], 0.0, starts=[[1000.0], [0.0]], max_iter=5)
    assert sols.attempts[0]["outcome"] == "not converged"
    assert all(abs(float(H(s, 0.0))) <= 1e-10 for s in sols) and len(sols) == 2
    assert len(sols) == sum(a["outcome"] == "new" for a in sols.attempts)


def test_deflated_continuation_discovers_a_disconnected_isola():
    F = scalar(((x - 2) ** 2 + p ** 2 - 1) * (x + 1 - 0.1 * p))
    ps = np.linspace(-1.95, 1.95, 40)
    brs = deflated_continuation(F, [-1.2], ps)
    line = [b for b in brs if len(b) == len(ps)]
    assert len(line) == 1 and np.allclose(line[0].x[:, 0], -1 + 0.1 * ps, atol=1e-10)
    circle = [b for b in brs if b is not line[0]]
    assert len(circle) == 2
    for b in circle:
        assert np.all(np.abs(b.p) < 1)
        assert np.max(np.abs((b.x[:, 0] - 2) ** 2 + b.p ** 2 - 1)) < 1e-9
    upper = [b for b in circle if b.x[0, 0] > 2]
    lower = [b for b in circle if b.x[0, 0] < 2]
    assert len(upper) == 1 and len(lower) == 1
    assert upper[0].p.min() < -0.9 and upper[0].p.max() > 0.9


# ---------------------------------------------------------------- fold curve and cusp

def test_fold_curve_satisfies_the_cusp_relation_and_the_cusp_is_located():
    F2 = ca.Function("F2", [x, p, q], [p + q * x - x ** 3])  # folds: q = 3x^2, p = -2x^3, 4q^3 = 27p^2
    F = ca.Function("F", [x, p], [p + 1.0 * x - x ** 3])
    b = trace(F, [-2.0], 6.0, -10.0, 10.0, direction=-1, ds=0.1)
    fold = min(b.folds, key=lambda s: s.p)  # x = +1/sqrt(3), p = -2/(3 sqrt(3))
    assert abs(fold.p + 2 / (3 * np.sqrt(3))) < 1e-12
    fc = trace_fold(F2, fold, 1.0, -1.0, 2.0, direction=-1, ds=0.05)
    P = fc.points
    assert {"p", "q", "x0", "cusp_test", "label"} <= set(P.columns)
    assert np.max(np.abs(4 * P.q ** 3 - 27 * P.p ** 2)) < 1e-9
    assert np.max(np.abs(P.q - 3 * P.x0 ** 2)) < 1e-9
    assert len(fc.cusps) == 1
    c = fc.cusps[0]
    assert c.located and abs(c.p) < 1e-10 and abs(c.q) < 1e-10 and abs(c.x[0]) < 1e-8
    assert P.loc[c.index, "label"] == "cusp"
    assert fc.stop_reason == "reached p_max" and P.q.iloc[-1] == 2.0
    assert np.sign(P.cusp_test.iloc[0]) != np.sign(P.cusp_test.iloc[-1])


def test_fold_curve_of_the_cstr_in_two_parameters():
    u = ca.SX.sym("u", 2)
    D = ca.SX.sym("D")
    B = ca.SX.sym("B")
    E = ca.exp(u[1])
    F2 = ca.Function("ab2", [u, D, B], [ca.vertcat(-u[0] + D * (1 - u[0]) * E,
                                                   -u[1] + D * B * (1 - u[0]) * E - 2.0 * u[1])])
    b = trace(cstr(), [0.0, 0.0], 0.0, 0.0, 0.15, ds=0.01, ds_max=0.1)
    fc = trace_fold(F2, b.folds[0], 14.0, 5.0, 14.5, direction=-1, ds=0.1, ds_max=0.5, max_steps=300)
    # exact fold curve: with c = 1 + beta = 3, u2 solves c u2^2 - B u2 + B = 0 and D = c u2 / ((B - c u2) e^u2)
    Bv, Dv, u2 = fc.points["q"], fc.points["p"], fc.points["x1"]
    assert np.max(np.abs(3 * u2 ** 2 - Bv * u2 + Bv)) < 1e-9
    assert np.max(np.abs(Dv - 3 * u2 / ((Bv - 3 * u2) * np.exp(u2)))) < 1e-10
    # the two fold branches meet at a cusp where the discriminant B^2 - 12 B vanishes: B = 12, u2 = 2
    assert len(fc.cusps) == 1
    c = fc.cusps[0]
    assert abs(c.q - 12.0) < 1e-9 and abs(c.x[1] - 2.0) < 1e-7
    assert abs(c.p - 3 * 2 / ((12 - 6) * np.exp(2))) < 1e-10


def test_fold_curve_from_a_bare_point_without_null_vector():
    from types import SimpleNamespace
    F2 = ca.Function("F2", [x, p, q], [p + q * x - x ** 3])
    fold = SimpleNamespace(x=np.array([1 / np.sqrt(3)]), p=-2 / (3 * np.sqrt(3)))
    fc = trace_fold(F2, fold, 1.0, -1.0, 2.0, direction=-1, ds=0.05)
    assert len(fc.cusps) == 1 and abs(fc.cusps[0].q) < 1e-10


# ---------------------------------------------------------------- sparse branch point (discrete elastica)

def elastica(N):
    h = 1.0 / (N + 1)
    u = ca.SX.sym("u", N)
    lam = ca.SX.sym("lam")
    return ca.Function("elastica", [u, lam], [ca.vertcat(0, u[:-1]) - 2 * u + ca.vertcat(u[1:], 0)
                                               + h * h * lam * ca.sin(u)])


def test_sparse_branch_point_at_the_exact_discrete_eigenvalue_and_switch():
    N = 200  # above the dense limit: SuperLU throughout, including the extended systems
    h = 1.0 / (N + 1)
    lam_bp = 2 * (1 - np.cos(np.pi * h)) / h ** 2  # first eigenvalue of the discrete Laplacian
    F = elastica(N)
    b = trace(F, np.zeros(N), 5.0, 0.0, 15.0, ds=0.5, ds_max=1.0, max_steps=100)
    assert b.stats["linear_solver"] == "superlu"
    assert len(b.branch_points) == 1
    bp = b.branch_points[0]
    assert bp.located and abs(bp.p - lam_bp) < 1e-10 * lam_bp
    # the null vector of the buckling mode is sin(pi x_i)
    mode = np.sin(np.pi * h * np.arange(1, N + 1))
    phi = bp.null_vectors[np.argmax(np.abs(bp.null_vectors[:, :N]).sum(axis=1))][:N]
    assert abs(abs(phi @ mode) / (np.linalg.norm(phi) * np.linalg.norm(mode)) - 1) < 1e-10
    nb = switch_branch(F, bp, 0.0, 15.0, ds=0.2, ds_max=0.5, max_steps=30)
    assert np.all(nb.p[1:] > bp.p)  # supercritical buckling
    assert np.max(np.abs(nb.x[-1])) > 0.5  # a buckled state, not the trivial one
    assert_converged(F, nb)


def test_bratu_4000_unknowns():
    N = 4000
    # x_scale = sqrt(N) makes the arclength an RMS norm of u, independent of N
    b = trace(bratu(N), np.zeros(N), 0.0, 0.0, 4.0, ds=0.1, ds_max=0.5, max_steps=40, x_scale=np.sqrt(N))
    assert len(b.folds) == 1
    f = b.folds[0]
    assert f.located and 0 < LAMBDA_STAR - f.p < 2e-7  # O(h^2) = 1.1e-7 here


def test_mx_function_that_cannot_be_expanded():
    # a LAPACK linear solve inside the graph keeps F an MX Function: the engine must work on MX too
    X = ca.MX.sym("X", 2)
    P = ca.MX.sym("P")
    A = ca.vertcat(ca.horzcat(2 + X[0] ** 2, 1), ca.horzcat(1, 3))
    s = ca.solve(A, ca.vertcat(1.0, 1.0), "lapacklu")
    F = ca.Function("F", [X, P], [ca.vertcat(P * X[0] - X[0] ** 3, X[1] - s[0])])
    b = trace(F, [0.0, 0.4], -1.0, -1.0, 1.0, ds=0.1)
    from samara_nlp.numerics.arclength import problems
    assert problems.get(F).cls is ca.MX
    assert len(b.branch_points) == 1 and abs(b.branch_points[0].p) < 1e-10
    nb = switch_branch(F, b.branch_points[0], -1.0, 1.0, ds=0.05)
    assert np.max(np.abs(nb.x[1:, 0] - np.sqrt(nb.p[1:]))) < 1e-9
    # x1 = s0(x0) = 2 / (3 (2 + x0^2) - 1) on every point
    assert np.max(np.abs(nb.x[:, 1] - 2 / (3 * (2 + nb.x[:, 0] ** 2) - 1))) < 1e-10


def test_branch_directions_of_crossing_lines():
    from samara_nlp.continuation import branch_directions
    F = scalar(x ** 2 - p ** 2)  # branches x = -p (traced) and x = p cross at the origin
    b = trace(F, [1.0], -1.0, -1.0, 1.0, ds=0.1)
    info = branch_directions(F, b.branch_points[0])
    t_old, t_new = info["t_old"], info["t_new"]
    assert abs(abs(t_old @ np.array([-1.0, 1.0])) / np.sqrt(2) - 1) < 1e-12
    assert abs(abs(t_new @ np.array([1.0, 1.0])) / np.sqrt(2) - 1) < 1e-12


def test_an_interrupt_keeps_the_points_traced():
    """Ctrl-C during a trace returns the converged points so far (stop reason "interrupted")."""
    F = scalar(x ** 2 + p - 1)
    calls = []

    def record(xv, pv):
        calls.append(pv)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return {}

    branch = trace(F, 1.0, 0.0, -1.0, 0.9, ds=0.05, record=record)
    assert branch.stop_reason == "interrupted"
    assert 3 <= len(branch.points) <= 6
    assert_converged(F, branch)


def test_two_parameter_function_is_the_residual_with_two_parameters_freed():
    import samara_nlp
    from samara_nlp.continuation.systems import two_parameter_function

    system = samara_nlp.build(samara_nlp.load_case("cases/seed001/acer_palmatum_printed.yaml"))
    F2 = two_parameter_function(system, "mass", "pitch_angle")
    x = system.x0 * 1.1
    p = system.p0.copy()
    p[system.p_index("mass")] *= 1.3
    p[system.p_index("pitch_angle")] = -0.2
    got = np.asarray(F2(x, p[system.p_index("mass")], p[system.p_index("pitch_angle")])).ravel()
    want = np.asarray(system.residual(x, p)).ravel()
    assert np.allclose(got, want, rtol=1e-14, atol=0) and not np.allclose(got, np.asarray(system.residual(x, system.p0)).ravel())


def test_steps_do_not_grow_with_the_number_of_unknowns_or_shrink_with_their_scale():
    """Issue 30: the arclength weighs the unknowns by their root mean square change relative to
    max(1, |u|) (``metric="relative"``): a fold (x0^2 + p^2 = 1) with 99 unknowns slaved to it
    (x_i = 2 + x0), well scaled or with a scale 100 times too small, takes the steps of the
    2-unknown problem; the Euclidean norm takes 5 times more (and 2000 steps do not reach the fold at
    the small scale)."""
    from samara_nlp.continuation import ContinuationOptions

    def points(n, scale=1.0, metric="relative"):
        x, p = ca.SX.sym("x", n), ca.SX.sym("p")
        F = ca.Function("F", [x, p], [ca.vertcat(x[0] ** 2 + p * p - 1.0, x[1:] - 2.0 - x[0])])
        xs = np.full(n, scale)
        xs[0] = 1.0
        x0 = np.full(n, 3.0)
        x0[0] = 1.0
        b = trace(F, x0, 0.0, -0.5, 1.5, ContinuationOptions(ds=0.02, ds_max=0.1, metric=metric), x_scale=xs)
        folds = [sp.p for sp in b.special_points if sp.kind == "fold"]
        assert folds == [pytest.approx(1.0, abs=1e-9)] and b.stop_reason == "reached p_min"
        return len(b.points)

    two = points(2)
    assert points(100) <= 1.1 * two and points(100, scale=0.01) <= 1.1 * two
    assert points(100, metric="euclidean") > 5 * two


def test_options_object_holds_the_defaults_and_refuses_nonsense():
    from samara_nlp.continuation import ContinuationOptions

    o = ContinuationOptions()
    assert o.with_(ds_max=1.0).ds_max == 1.0 and o.ds_max == 0.1    # frozen: a copy changes
    with pytest.raises(TypeError, match="unknown option 'dsmax'"):
        o.with_(dsmax=1.0)
    for bad in (dict(ds=0.0), dict(ds=0.5, ds_max=0.1), dict(direction=0), dict(metric="l1"),
                dict(max_steps=0), dict(nominal_distance=float("nan"))):
        with pytest.raises(ValueError):
            o.with_(**bad)


def test_switched_branches_at_a_pitchfork_of_a_case_system():
    """samara continue --switch's engine: at a located simple branch point of a traced branch, the other
    branch is traced both ways (a pitchfork x^3 - mu x = 0 built as an EquilibriumSystem)."""
    import casadi as ca
    import numpy as np

    from samara_nlp.continuation.systems import continue_parameter, switched_branches
    from samara_nlp.core.system import EquilibriumSystem

    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    r = ca.vertcat(x[0] ** 3 - p[0] * x[0], x[1] - 1.0)
    system = EquilibriumSystem("pitchfork", x, p, r, x_names=["a", "b"], p_names=["mu"], r_names=["ra", "rb"],
                               x0=np.array([0.0, 1.0]), p0=np.array([-1.0]))
    branch, _ = continue_parameter(system, "mu", 1.0)
    bps = [sp for sp in branch.special_points if sp.kind == "branch_point"]
    assert bps and bps[0].p == pytest.approx(0.0, abs=1e-6)
    out = switched_branches(system, branch)
    got = [b for _, _, b in out if not isinstance(b, Exception)]
    assert len(got) == 2
    for b in got:      # the new branches: a = +-sqrt(mu)
        xs = np.asarray(b.x, float)
        mu = branch.meta["origin"] + branch.meta["scale"] * np.asarray(b.p, float)
        far = mu > 0.1
        assert far.any() and np.allclose(xs[far, 0] ** 2, mu[far], rtol=1e-6)


def test_a_spin_verdict_change_without_a_fold_is_said_to_be_the_criterions():
    """The spin slope 1/(J^-1)[Omega, Q] = +-det J / det J_held changes sign where det J does (a fold) or
    where the held balances go singular (through infinity). The second is said in continue's output; a change
    at a located fold is not (an audit saw a C172-like airplane's verdict flip four times along a smooth
    branch: slopes -0.45 -> 1.64, 6.73 -> -2.66 ... with no fold)."""
    from types import SimpleNamespace

    import numpy as np

    from samara_nlp.interface.commands.continuation import _criterion_changes

    pts = {"cg.chord_fraction": np.array([0.30, 0.28, 0.26, 0.24, 0.22]),
           "spin_torque_slope_n_m_s": np.array([-1.0, -0.5, 2.0, 1.0, -3.0]),
           "stable": np.array([True, True, False, False, True])}
    fold_at = SimpleNamespace(kind="fold", p=0.23)
    lines = _criterion_changes(pts, SimpleNamespace(special_points=[fold_at]), "cg.chord_fraction", "")
    assert len(lines) == 1 and "between cg.chord_fraction = 0.28 and 0.26" in lines[0]
    assert "no fold between" in lines[0] and "held" in lines[0]
    assert len(_criterion_changes(pts, SimpleNamespace(special_points=[]), "cg.chord_fraction", "")) == 2
