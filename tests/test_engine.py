"""The engine on tiny systems with known answers, and its explicit failures."""
import casadi as ca
import numpy as np
import pytest

import samara_nlp
from samara_nlp import EquilibriumSystem
from samara_nlp.numerics.checks import check_jacobian
from samara_nlp.solve import SolverError, ipopt, newton, solve


def quadratic(p0=(2.0,), x0=(1.0,), **kw):
    x = ca.SX.sym("x")
    p = ca.SX.sym("p")
    return EquilibriumSystem("sqrt", x, p, x ** 2 - p, x_names=["x"], p_names=["a"], r_names=["square"],
                             y=ca.vertcat(2 * x), y_names=["twice_x"], x0=x0, p0=p0, **kw)


def test_newton_finds_sqrt():
    s = quadratic()
    sol = solve(s)
    assert sol.converged and abs(sol.x["x"] - np.sqrt(2)) < 1e-11  # |r| <= 1e-10 at the stop
    assert sol.outputs["twice_x"] == pytest.approx(2 * np.sqrt(2), rel=1e-11)
    assert sol.iterations <= 6 and sol.residual_norm <= 1e-10


def test_new_parameter_value_does_not_rebuild():
    s = quadratic()
    t = s.with_parameters({"a": 9.0})
    assert t.residual is s.residual and t.jacobian is s.jacobian
    assert solve(t).x["x"] == pytest.approx(3.0, rel=1e-12)


def test_no_real_root_is_reported_not_converged():
    s = quadratic(p0=(-1.0,))
    sol = solve(s, method="newton")
    assert not sol.converged
    assert "square" in sol.message and "not converged" in sol.message
    assert sol.worst[0][0] == "square"
    with pytest.raises(SolverError):
        solve(s, method="newton", raise_on_failure=True)


def test_iteration_budget_is_not_success():
    s = quadratic(x0=(1e3,))
    sol = newton(s, max_iter=2)
    assert not sol.converged and sol.iterations == 2 and "2 iterations" in sol.message


def test_nan_start_is_reported():
    x = ca.SX.sym("x")
    s = EquilibriumSystem("log", x, ca.SX.sym("p", 0), ca.log(x) - 1, x_names=["x"], p_names=[], r_names=["log"],
                          x0=[-1.0], p0=[])
    sol = newton(s)
    assert not sol.converged and "not finite" in sol.message


def test_bounds_select_the_root():
    s = quadratic(x0=(-0.5,), x_lb=[-10], x_ub=[-0.1])
    sol = solve(s, method="newton")
    assert sol.converged and sol.x["x"] == pytest.approx(-np.sqrt(2), rel=1e-12)


def test_ipopt_feasibility_respects_bounds():
    s = quadratic(x0=(5.0,), x_lb=[0.0], x_ub=[10.0])
    sol = ipopt(s)
    assert sol.converged and sol.x["x"] == pytest.approx(np.sqrt(2), rel=1e-10)


def test_sparse_newton_path_large_system():
    # n = 400 > the dense limit: tridiagonal x_i^3 + x_i - x_{i-1}/4 - x_{i+1}/4 = b_i
    n = 400
    x = ca.SX.sym("x", n)
    b = ca.SX.sym("b", n)
    xm = ca.vertcat(0, x[:-1])
    xp = ca.vertcat(x[1:], 0)
    r = x ** 3 + x - 0.25 * (xm + xp) - b
    rng = np.random.default_rng(1)
    target = rng.uniform(-1, 1, n)
    bv = target ** 3 + target - 0.25 * (np.r_[0, target[:-1]] + np.r_[target[1:], 0])
    s = EquilibriumSystem("tri", x, b, r, x_names=[f"x{i}" for i in range(n)], p_names=[f"b{i}" for i in range(n)],
                          r_names=[f"r{i}" for i in range(n)], x0=np.zeros(n), p0=bv)
    sol = solve(s, method="newton")
    assert sol.converged and np.max(np.abs(sol.x_vec - target)) < 1e-10
    assert s.jacobian(s.x0, s.p0).nnz() == 3 * n - 2   # sparse, exact


def test_hold_releases_an_equation():
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p")
    r = ca.vertcat(x[0] + x[1] - p, x[0] - 2 * x[1])
    s = EquilibriumSystem("lin", x, p, r, x_names=["u", "v"], p_names=["p"], r_names=["sum", "ratio"],
                          x0=[0, 0], p0=[3.0])
    h = s.hold(["v"], release=["ratio"])
    assert h.x_names == ["u"] and h.p_names == ["p", "v"] and h.y_names[-1] == "residual.ratio"
    sol = solve(h.replace(p0=[3.0, 0.5]))
    assert sol.x["u"] == pytest.approx(2.5) and sol.outputs["residual.ratio"] == pytest.approx(1.5)
    assert s.hold(["v"], release=["ratio"]).residual is h.residual   # built once


def test_held_newton_data_is_the_block_of_the_parents():
    """A held system evaluates (r, J) through its parent's Function, sliced: the same as differentiating
    the held residual itself, with the held unknowns given out of their order in x."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 2)
    r = ca.vertcat(x[0] ** 2 + x[3] * x[1] - p[0], ca.sin(x[1]) * x[2] + p[1], x[2] ** 3 - x[0] * x[3],
                   ca.exp(x[3]) - x[1] * p[0])
    s = EquilibriumSystem("four", x, p, r, x_names=["a", "b", "c", "d"], p_names=["p", "q"],
                          r_names=["r0", "r1", "r2", "r3"], x0=np.zeros(4), p0=[1.0, 2.0])
    h = s.hold(["d", "a"], release=["r2", "r0"])
    g = h.graph
    xk, ph = np.array([0.3, -0.7]), np.array([1.1, 0.4, 0.25, -0.6])      # b, c; p, q, d, a
    rv, nz = g.fast_newton(xk, ph)
    J = g.fast_newton.patterns[1].dense(nz)
    own = ca.Function("own", [g.x_sym, g.p_sym], [g.r_expr, ca.jacobian(g.r_expr, g.x_sym)])
    r_own, J_own = (np.asarray(v.full(), float) for v in own(xk, ph))
    assert np.allclose(rv, r_own.ravel(), rtol=0, atol=1e-14) and np.allclose(J, J_own, rtol=0, atol=1e-14)
    assert np.allclose(np.asarray(h.jacobian(xk, ph).full()), J_own, rtol=0, atol=1e-14)
    full = s.eval_residual(np.array([-0.6, 0.3, -0.7, 0.25]), np.array([1.1, 0.4]))
    assert np.allclose(rv, full[[1, 3]], rtol=0, atol=1e-14)


def test_held_residual_and_outputs_are_the_parents_sliced():
    """A held system's residual and outputs (the parent's outputs, then the released residuals) come from
    the parent's evaluations at the assembled unknowns: equal to its own graph's, also held twice."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 2)
    r = ca.vertcat(x[0] ** 2 + x[3] * x[1] - p[0], ca.sin(x[1]) * x[2] + p[1], x[2] ** 3 - x[0] * x[3],
                   ca.exp(x[3]) - x[1] * p[0])
    y = ca.vertcat(x[0] * x[1] + p[1], ca.cos(x[2]))
    s = EquilibriumSystem("four", x, p, r, y=y, x_names=["a", "b", "c", "d"], p_names=["p", "q"],
                          r_names=["r0", "r1", "r2", "r3"], y_names=["ab", "cc"], x0=np.zeros(4), p0=[1.0, 2.0])
    h = s.hold(["d", "a"], release=["r2", "r0"])
    hh = h.hold(["c"], release=["r3"])
    for sys_, xk, ph in ((h, np.array([0.3, -0.7]), np.array([1.1, 0.4, 0.25, -0.6])),
                         (hh, np.array([0.3]), np.array([1.1, 0.4, 0.25, -0.6, -0.7]))):
        g = sys_.graph
        r_own = np.asarray(g.residual(xk, ph).full(), float).ravel()
        y_own = np.asarray(g.outputs(xk, ph).full(), float).ravel()
        np.testing.assert_allclose(sys_.eval_residual(xk, ph), r_own, rtol=0, atol=1e-14)
        out = sys_.eval_outputs(xk, ph)
        assert list(out) == sys_.y_names
        np.testing.assert_allclose([out[k] for k in sys_.y_names], y_own, rtol=0, atol=1e-14)
    assert hh.y_names[-2:] == ["residual.r0", "residual.r3"]


def test_check_jacobian_detects_a_wrong_derivative():
    s = quadratic()
    err, _, _ = check_jacobian(s, [1.3], [2.0])
    assert err < 1e-8
    # a Jacobian corrupted on purpose is caught: the check can fail
    bad = quadratic()
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    bad._graph.__dict__["jacobian"] = ca.Function("jacobian", [x, p], [3 * x])
    err, _, _ = check_jacobian(bad, [1.3], [2.0])
    assert err > 0.1


def test_global_homotopy_where_newton_diverges():
    """atan(x) = 0 from x0 = 3: Newton's full steps diverge and the line search
    crawls; the global homotopy's path x(t) = tan((1 - t) atan(3)) reaches the root."""
    from samara_nlp.solve import global_homotopy
    x = ca.SX.sym("x")
    s = EquilibriumSystem("atan", x, ca.SX.sym("p", 0), ca.atan(x), x_names=["x"], p_names=[], r_names=["atan"],
                          x0=[3.0], p0=[])
    sol = global_homotopy(s)
    assert sol.converged and abs(sol.x["x"]) < 1e-10 and "global homotopy" in sol.method
    bad = EquilibriumSystem("noroot", x, ca.SX.sym("p", 0), x ** 2 + 1, x_names=["x"], p_names=[],
                            r_names=["square"], x0=[1.0], p0=[])
    assert not global_homotopy(bad).converged


def test_newton_frees_the_last_factors_before_the_next():
    """At most one factorisation alive in the Newton kernel: the last is released before the next is made
    (at the decelerator's 80 x 40 two alive at once cost 110-145 MiB of peak memory, docs/benchmarks.md)."""
    import gc
    import weakref

    from samara_nlp.numerics.linalg import DenseSolve
    from samara_nlp.numerics.newton import NewtonOptions
    from samara_nlp.numerics.newton import newton as kernel

    alive = []

    class Problem:            # r(x) = x^3 - 8 componentwise, J = 3 x^2
        def linearize(self, x):
            gc.collect()
            alive.append(sum(ref() is not None for ref in made))
            lu = DenseSolve(np.diag(3 * x ** 2))
            made.append(weakref.ref(lu))
            return x ** 3 - 8, lu, None

        def residual(self, x):
            return x ** 3 - 8

    made = []
    res = kernel(Problem(), np.array([1.0, 5.0]), NewtonOptions(tol=1e-12, max_iter=50))
    assert res.converged and np.allclose(res.x, 2.0)
    assert len(alive) > 3 and max(alive) == 0, alive


def test_newton_without_factors_at_the_root_saves_one_linearisation():
    """``factor_at_root=False``: the root is recognised from the line search's residual, not linearised again
    (one factorisation fewer per solve); a start that is already a root is not factorised at all. The
    iterates and the root are the same as with the default."""
    from samara_nlp.numerics.linalg import DenseSolve
    from samara_nlp.numerics.newton import NewtonOptions
    from samara_nlp.numerics.newton import newton as kernel

    class Cube:              # r(x) = x^3 - 8 componentwise
        def __init__(self):
            self.n_lin = 0

        def linearize(self, x):
            self.n_lin += 1
            return x ** 3 - 8, DenseSolve(np.diag(3 * x ** 2)), None

        def residual(self, x):
            return x ** 3 - 8

    out = {}
    for at_root in (True, False):
        for x0 in (np.array([1.0, 5.0]), np.array([2.0, 2.0])):
            pr = Cube()
            res = kernel(pr, x0, NewtonOptions(tol=1e-12, max_iter=50, factor_at_root=at_root))
            assert res.converged and np.max(np.abs(res.x ** 3 - 8)) <= 1e-12
            out[at_root, x0[1]] = (pr.n_lin, res.iterations, res.x)
    assert out[False, 5.0][0] == out[True, 5.0][0] - 1 and out[False, 5.0][1] == out[True, 5.0][1]
    np.testing.assert_array_equal(out[False, 5.0][2], out[True, 5.0][2])
    assert out[True, 2.0][0] == 1 and out[False, 2.0][0] == 0
    # with step_tol the update at the root is part of the test: the option then changes nothing
    pr = Cube()
    res = kernel(pr, np.array([2.0, 2.0]), NewtonOptions(tol=1e-12, step_tol=1e-12, factor_at_root=False))
    assert res.converged and pr.n_lin == 1


def test_newton_chord_steps_reuse_factors_only_while_they_contract():
    """``reuse``: after a full step that cut the merit to ``reuse_merit``, up to ``reuse`` chord steps on the
    same factors, each kept only if it cuts the merit as much; the same root to tol with fewer
    factorisations. Never with the factors wanted at the root, with a watchdog, or with ``reuse=0``."""
    from samara_nlp.numerics.linalg import DenseSolve
    from samara_nlp.numerics.newton import NewtonOptions
    from samara_nlp.numerics.newton import newton as kernel

    class Cube:              # r(x) = x^3 - 8 + 0.1 x, recorded: every residual and every linearisation
        def __init__(self):
            self.n_lin, self.at, self.lin_at = 0, [], []

        def linearize(self, x):
            self.n_lin += 1
            self.lin_at.append(x.copy())
            return x ** 3 - 8 + 0.1 * x, DenseSolve(np.diag(3 * x ** 2 + 0.1)), None

        def residual(self, x):
            self.at.append(x.copy())
            return x ** 3 - 8 + 0.1 * x

    def run(**kw):
        pr = Cube()
        res = kernel(pr, np.array([6.0]), NewtonOptions(tol=1e-12, max_iter=50, **kw))
        assert res.converged and abs(res.x[0] ** 3 - 8 + 0.1 * res.x[0]) <= 1e-12
        return pr, res

    plain, r0 = run(factor_at_root=False)
    chord, r2 = run(factor_at_root=False, reuse=2)
    assert chord.n_lin < plain.n_lin, (chord.n_lin, plain.n_lin)
    assert abs(r2.x[0] - r0.x[0]) <= 1e-12
    # the chord steps: consecutive points reached without a linearisation between them
    f = lambda x: abs(x[0] ** 3 - 8 + 0.1 * x[0])         # noqa: E731
    lin = {float(x[0]) for x in chord.lin_at}
    points = [x for x in chord.at]
    kept = [(a, b) for a, b in zip(points, points[1:]) if float(a[0]) not in lin and f(b) < f(a)]
    assert kept, "no chord step was taken"
    assert all(f(b) <= 0.5 * f(a) * (1 + 1e-12) or f(a) <= 1e-12 for a, b in kept)
    # far from the root (x0 = 6, the Jacobian changing fast) the first steps are Newton steps
    assert chord.lin_at[0][0] == 6.0 and len(chord.lin_at) >= 3
    assert run(factor_at_root=True, reuse=2)[0].n_lin == run(factor_at_root=True)[0].n_lin
    assert run(factor_at_root=False, reuse=2, watchdog=3)[0].n_lin == run(factor_at_root=False, watchdog=3)[0].n_lin


def test_newton_at_the_residuals_rounding_floor_is_converged_despite_its_update():
    """A residual within tol that no step reduces (its rounding floor) is converged even where the next
    update, rounding amplified by an ill-conditioned Jacobian, exceeds step_tol; a residual above tol there
    is a failure. (Continuation refused a woven 12 x 6 decelerator's start, |r| 4e-11, update 2.7e-9.)"""
    from samara_nlp.numerics.linalg import DenseSolve
    from samara_nlp.numerics.newton import NewtonOptions
    from samara_nlp.numerics.newton import newton as kernel

    class Floor:             # the residual is rounding: the same whatever x; J with condition 1e6
        def __init__(self, level):
            self.f = np.array([level, -level])

        def linearize(self, x):
            return self.f, DenseSolve(np.diag([1.0, 1e-6])), None

        def residual(self, x):
            return self.f

    opts = NewtonOptions(tol=1e-9, step_tol=1e-9, max_iter=20)
    at_floor = kernel(Floor(4e-11), np.array([1.0, 1.0]), opts)
    assert at_floor.converged and "rounding floor" in at_floor.message
    assert np.max(np.abs(at_floor.step)) > 1e-9 * 2          # the update is not below step_tol
    above = kernel(Floor(4e-8), np.array([1.0, 1.0]), opts)
    assert not above.converged and "line search" in above.message


def test_continuation_starts_from_a_solve_at_its_rounding_floor(cli, tmp_path):
    """The woven 12 x 6 decelerator: solve converges (|r| 2e-11); continue refused its start (the next update
    2.7e-9 against step_tol 2.1e-9) with 'p = 0' and residual indices. Now it traces; a start that really
    fails names the parameter's value and the equations."""
    from conftest import CASES

    res = cli("continue", CASES / "decelerator" / "test4.yaml", "--set", "fabric.membrane=woven",
              "--set", "mesh.strips=12", "--set", "mesh.chord_nodes=6", "--param", "tip_mass.weight",
              "--to", "0.2825 lb", "--out", tmp_path / "c.csv", "--no-progress")
    assert "start point did not converge" not in res.stderr, res.stderr
    assert res.returncode == 0, res.stderr


def test_homotopy_step_doubles_only_after_an_easy_step():
    """x^2 = a, a walked from 1 to 4 in 4 steps: the stage's t = 0 re-solve does not double the step, an easy
    step (at most half the iteration cap) does; with a cap of 6 each step (4-5 iterations) is hard and the
    step stays a quarter."""
    from samara_nlp.core import Stage
    from samara_nlp.solve import homotopy

    s = quadratic(p0=(1.0,), x0=(1.0,))
    stage = [Stage({"a": (1.0, 4.0)}, steps=4)]
    easy = homotopy(s, stage, tol=1e-10, max_iter=30)
    assert easy.converged and easy.solution.x["x"] == pytest.approx(2.0, rel=1e-10)
    assert [t for _, t, *_ in easy.trail] == [0.0, 0.25, 0.75, 1.0]
    hard = homotopy(s, stage, tol=1e-10, max_iter=6)
    assert hard.converged and all(it > 3 for _, t, _, it, _ in hard.trail if t > 0)
    assert [t for _, t, *_ in hard.trail] == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_homotopy_solves_its_points_before_the_end_to_tol_between():
    """Points before a stage's end are only starts: solved to ``tol_between``, the end to ``tol``, in fewer
    Newton iterations than with every point to ``tol``."""
    from samara_nlp.core import Stage
    from samara_nlp.solve import homotopy

    s = quadratic(p0=(1.0,), x0=(1.0,))
    loose = homotopy(s, [Stage({"a": (1.0, 4.0)}, steps=4, tol_between=1e-3)], tol=1e-10)
    tight = homotopy(s, [Stage({"a": (1.0, 4.0)}, steps=4)], tol=1e-10)
    assert loose.converged and loose.solution.x["x"] == pytest.approx(2.0, rel=1e-10)
    *between, end = loose.trail
    assert all(r <= 1e-3 for *_, r in between) and any(r > 1e-10 for *_, r in between) and end[4] <= 1e-10
    assert sum(it for _, _, _, it, _ in loose.trail) < sum(it for _, _, _, it, _ in tight.trail)


def test_homotopy_points_after_a_failed_step_are_solved_to_tol():
    """Once a step of a stage has failed, the stage's later points are solved to ``tol``, not to
    ``tol_between`` (a retry from a loosely met point crawled at the decelerator's 160 x 80). Before this rule
    the points after the first failure here were met to 1e-5 ... 7.5e-3."""
    from samara_nlp.core import Stage
    from samara_nlp.solve import homotopy

    s = quadratic(p0=(1.0,), x0=(1.0,))
    res = homotopy(s, [Stage({"a": (1.0, 1e4)}, steps=1, geometric=True, tol_between=1e-2)], tol=1e-12,
                   max_iter=2)
    assert res.converged and res.solution.x["x"] == pytest.approx(100.0, rel=1e-10)
    first_fail = next(i for i, (_, _, ok, *_) in enumerate(res.trail) if not ok)
    later = [r for _, t, ok, _, r in res.trail[first_fail + 1:] if ok and t < 1]
    assert later and all(r <= 1e-12 for r in later), res.trail


def test_homotopy_stage_gives_up_after_its_max_failures():
    """A stage with ``max_failures`` stops after that many failed steps (a stage with a cheaper way round
    it, StartStep.otherwise) instead of halving down to the minimum fraction."""
    from samara_nlp.core import Stage
    from samara_nlp.solve import homotopy

    s = quadratic(p0=(1.0,), x0=(1.0,))
    far = {"a": (1.0, 1e6)}
    halving = homotopy(s, [Stage(far, steps=1, geometric=True)], tol=1e-10, max_iter=2)
    capped = homotopy(s, [Stage(far, steps=1, geometric=True, max_failures=1)], tol=1e-10, max_iter=2)
    assert halving.converged and sum(1 for _, t, ok, *_ in halving.trail if not ok) > 2
    assert not capped.converged and sum(1 for _, t, ok, *_ in capped.trail if not ok) == 2
    assert not capped.trail[-1][2]


def test_a_failed_start_step_is_replaced_by_its_otherwise_steps():
    """``StartStep.otherwise``: run from the point before the failed step, in its place; the recipe goes on
    after them, or stops where they fail."""
    from samara_nlp.core import StartStep
    from samara_nlp.solve.start import run_start

    s = quadratic(p0=(9.0,), x0=(100.0,))
    short = StartStep("newton", max_iter=1)
    x, done = run_start(s, s.p0, (short,))
    assert done == 0 and x[0] == 100.0
    rescued = StartStep("newton", max_iter=1, otherwise=(StartStep("newton", max_iter=60),))
    x, done = run_start(s, s.p0, (rescued, StartStep("newton", max_iter=5)))
    assert done == 2 and x[0] == pytest.approx(3.0, rel=1e-9)
    hopeless = StartStep("newton", max_iter=1, otherwise=(StartStep("newton", max_iter=2),))
    x, done = run_start(s, s.p0, (hopeless,))
    assert done == 0 and x[0] == 100.0


def test_worst_equations_where_the_residual_is_not_finite_say_so():
    from samara_nlp.solve.result import worst_text

    names = ["a", "b", "c", "d"]
    # NaNs ranked first named arbitrary equations "= nan (scaled nan)" (an audit)
    assert worst_text(names, [1.0, np.nan, 2.0, np.inf], [1.0, np.nan, 2.0, np.inf]) == \
        "the residual is not finite (outside the model's domain) in b, d"
    assert worst_text(names, [1.0, -5.0, 2.0, 0.0], [0.1, -0.5, 0.2, 0.0], 2) == "b = -5 (scaled -0.5), c = 2 (scaled 0.2)"


def test_a_lifted_start_step_runs_on_the_lifted_system_and_hands_its_point_on():
    """``StartStep.lift``: the step runs on the lifted system from ``up(x, p)`` and returns ``down`` of its
    point; the next step of the same lift goes on from the lifted point itself (a lifted cord net's taus
    are not recomputed between its inner/outer and its narrowing), and ``base`` sums the base system's
    equations with the lifted ones."""
    from samara_nlp.core import StartStep
    from samara_nlp.solve.start import run_start

    s = quadratic(p0=(9.0,), x0=(5.0,))
    X, p = ca.MX.sym("X", 2), ca.MX.sym("p")
    # x^2 - a = 0 lifted by y = x^2: (y - x^2) + (x^2 - a) from the base, and y - x^2 = 0
    extra = ca.vertcat(X[1] - X[0] ** 2, X[1] - X[0] ** 2)
    J = ca.jacobian(extra, X)
    lifted = EquilibriumSystem("lifted sqrt", X, p, extra, jacobian=J, jacobian_residual=extra, base=s,
                               x_names=["x", "y"], p_names=["a"], r_names=["square", "lift"], x0=(5.0, 25.0),
                               p0=(9.0,))
    Xv = np.array([2.0, 7.0])
    np.testing.assert_allclose(lifted.eval_residual(Xv, [9.0]), [7.0 - 9.0, 7.0 - 4.0])
    r, nz = lifted.graph.fast_newton(Xv, np.array([9.0]))
    np.testing.assert_allclose(r, [-2.0, 3.0])
    np.testing.assert_allclose(lifted.graph.fast_newton.patterns[1].dense(nz), [[0.0, 1.0], [-4.0, 1.0]])
    ups = []

    def lift(system):
        def up(x, pp):
            ups.append(x.copy())
            return np.array([x[0], x[0] ** 2])
        return lifted, up, lambda Xl: Xl[:1].copy()

    steps = (StartStep("newton", tol=1e-3, lift=lift), StartStep("newton", lift=lift),
             StartStep("newton"))
    x, done = run_start(s, s.p0, steps)
    assert done == 3 and x[0] == pytest.approx(3.0, rel=1e-10)
    assert len(ups) == 1 and ups[0][0] == 5.0
