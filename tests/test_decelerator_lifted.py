"""The cord net lifted for the refined start (issue 30, twelfth pass): each cord's taut elongation tau an
unknown with its complementarity tau (tau - e) = w^2 / 4 (models/decelerator/lifted.py)."""
import casadi as ca
import numpy as np
import pytest

import samara_nlp
from samara_nlp.models.decelerator import lifted as L
from samara_nlp.models.decelerator import start as S
from samara_nlp.numerics import linalg

from conftest import CASES

TEST6 = CASES / "decelerator" / "test6.yaml"


def _system(Nc, Ns, **overrides):
    return samara_nlp.build(samara_nlp.load_case(TEST6, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns,
                                                                     **overrides}))


def _points(s, rng, n=3):
    xs, _ = s.scales()
    return [s.x0 + 1e-3 * xs * rng.standard_normal(s.nx) for _ in range(n)]


@pytest.mark.parametrize("Nc, Ns", [(10, 5), (4, 3)])
def test_lifted_residual_at_the_smoothed_taus_is_the_models(Nc, Ns):
    """At tau = ramp(e) the force rows are the model's to rounding and the complementarity rows vanish, at
    the case's switch and at a wide one: the lifted system has the model's roots."""
    s = _system(Nc, Ns)
    ls, up, down = L.lift(s)
    assert ls.info["local_unknowns"] == ls.nx - s.nx == len(L.cord_elements(s.info["structure"]))
    for w in (None, 1e-4):
        p = s.p0.copy()
        if w is not None:
            p[s.p_index("fabric.slack_strain_width")] = w
        _, rs = s.scales(p)
        for x in _points(s, np.random.default_rng(Nc)):
            X = up(x, p)
            np.testing.assert_array_equal(down(X), x)
            r = ls.eval_residual(X, p)
            _, rsl = ls.scales(p)
            assert np.max(np.abs(r[:s.nx] - s.eval_residual(x, p)) / rs) < 1e-9
            assert np.max(np.abs(r[s.nx:] / rsl[s.nx:])) < 1e-9
            assert np.all(X[s.nx:] > 0)


@pytest.mark.parametrize("Nc, Ns", [(4, 3), (10, 5)])
def test_lifted_jacobian_is_the_derivative_of_the_lifted_residual(Nc, Ns):
    """The lifted Jacobian (the model's assembled one plus the cords' lifted element Jacobians, summed by
    index) against CasADi's derivative of the whole lifted residual as one SX graph, and against central
    differences (their error falls as h^2: a wrong entry would not)."""
    s = _system(Nc, Ns)
    ls, up, _ = L.lift(s)
    flat = ls.residual.expand()
    X_, p_ = ca.SX.sym("x", ls.nx), ca.SX.sym("p", len(ls.p_names))
    jac = ca.Function("J", [X_, p_], [ca.jacobian(flat(X_, p_), X_)])
    xs, rs = ls.scales()
    rng = np.random.default_rng(7)
    for x in _points(s, rng, 2):
        X = up(x, s.p0) * (1 + 1e-3 * rng.standard_normal(ls.nx) * (np.arange(ls.nx) >= s.nx))   # off tau = ramp(e)
        r, nz = ls.graph.fast_newton(X, s.p0)
        J = ls.graph.fast_newton.patterns[1].csc(nz).toarray()
        np.testing.assert_array_equal(r, ls.eval_residual(X, s.p0))
        Jref = np.asarray(ca.DM(jac(X, s.p0)))
        assert np.max(np.abs(J - Jref)) <= 1e-12 * np.max(np.abs(Jref))
        v = xs * rng.standard_normal(ls.nx)
        errs = []
        for h in (1e-5, 1e-6):
            fd = (ls.eval_residual(X + h * v, s.p0) - ls.eval_residual(X - h * v, s.p0)) / (2 * h)
            errs.append(np.max(np.abs(J @ v - fd) / rs))
        assert errs[1] < 0.05 * errs[0] or errs[1] < 1e-6 * np.max(np.abs(J @ v) / rs)


def test_a_held_lifted_system_factorises_as_its_models_held_jacobian():
    """The inner problem of the lifted system: its condensed factorisation shares the model's held
    Jacobian's pattern and ordering, and its Newton step solves the lifted linear system."""
    s = _system(20, 10)
    ls, up, _ = L.lift(s)
    hold, release = list(s.hints.inner.hold), list(s.hints.inner.release)
    hm, hl = s.hold(hold, release), ls.hold(hold, release)
    pm, pl = hm.graph.fast_newton.patterns[1], hl.graph.fast_newton.patterns[1]
    f_m = linalg.factory_for(pm.shape, pm.row, pm.colind)
    f_l = linalg.factory_for(pl.shape, pl.row, pl.colind, hl.nx - hm.nx)
    assert f_l.schur is f_m
    X = up(s.x0, s.p0)
    hi = [ls.x_index(n) for n in hold]
    keep = [i for i in range(ls.nx) if i not in hi]
    ph = np.concatenate([s.p0, X[hi]])
    r, nz = hl.graph.fast_newton(X[keep], ph)
    d = f_l.factor(nz).solve(r)
    A = pl.csc(nz)
    assert np.max(np.abs(A @ d - r)) < 1e-9 * np.max(np.abs(r))


def _refined_starts_20x10(**variants):
    """20 x 10 from its interpolated 10 x 5 root by each variant's start steps, then Newton: {name: (sparse
    LUs, steps done, solution)}, counted by the engine (deterministic)."""
    import importlib
    SS = importlib.import_module("samara_nlp.solve.start")
    coarse, fine = _system(10, 5), _system(20, 10)
    x0 = S.interpolate_start(coarse, samara_nlp.solve(coarse).x_vec, fine)
    out = {}
    for name, steps in variants.items():
        n0 = linalg.factorizations()["sparse"]
        x, done = SS.run_start(fine, fine.p0, steps, x0)
        sol = samara_nlp.solve(fine, x0=x, method="newton")
        out[name] = (linalg.factorizations()["sparse"] - n0, done, sol)
    return out


def test_the_refined_start_lifted_takes_fewer_factorisations_to_the_same_root():
    """20 x 10 from its 10 x 5 root: the model's refined start with its middle switch, inner/outer and
    narrowing on the lifted net against the same steps on the model alone (the eleventh pass's path), counted
    in sparse LUs (deterministic); both land on one root."""
    import dataclasses
    plain = tuple(dataclasses.replace(st, lift=None) for st in S.REFINED_START)
    assert [st.lift is not None for st in S.REFINED_START] == [False, True, True, True]
    out = _refined_starts_20x10(lifted=S.REFINED_START, model=plain)
    (n_l, done_l, sol_l), (n_m, done_m, sol_m) = out["lifted"], out["model"]
    assert done_l == done_m == 4 and sol_l.converged and sol_m.converged
    assert n_l < 0.6 * n_m, (n_l, n_m)
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"):
        assert sol_l.outputs[k] == pytest.approx(sol_m.outputs[k], rel=1e-8)


def test_the_refined_starts_chord_steps_save_factorisations_on_the_same_root():
    """20 x 10 from its 10 x 5 root: the refined start's steps with their chord steps (``StartStep.chords``,
    carried to every Newton solve of the step) against the same steps without, counted in sparse LUs
    (deterministic; 62 against 72 when measured); both land on one root."""
    import dataclasses
    assert all(st.chords == S.CHORDS > 0 for st in S.REFINED_START)
    assert all(st.chords == 0 for st in S.REFINED_START[3].otherwise)
    none = tuple(dataclasses.replace(st, chords=0) for st in S.REFINED_START)
    out = _refined_starts_20x10(chords=S.REFINED_START, none=none)
    (n_c, done_c, sol_c), (n_0, done_0, sol_0) = out["chords"], out["none"]
    assert done_c == done_0 == 4 and sol_c.converged and sol_0.converged
    assert n_c <= n_0 - 5, (n_c, n_0)
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"):
        assert sol_c.outputs[k] == pytest.approx(sol_0.outputs[k], rel=1e-8)


def test_an_intermediate_mesh_is_only_a_start_for_the_next():
    """40 x 20 from the case: 20 x 10, between it and the seed's 10 x 5, is brought only to the full system
    at the middle switch (``Refinement.between``), not narrowed and solved; against the same sequence with
    every level solved, counted in sparse LUs (deterministic; 94 against 104 when measured), on one root.
    Up to 80 x 40 the levels are starts; 160 x 80 starts from solved ones (from an unsolved 80 x 40 its
    middle switch failed)."""
    import dataclasses
    fine = _system(40, 20)
    ref = fine.hints.refinement
    solved = fine.replace(hints=dataclasses.replace(fine.hints, refinement=dataclasses.replace(ref, between=None)))
    out = {}
    for name, system in (("between", fine), ("solved", solved)):
        n0 = linalg.factorizations()["sparse"]
        sol = samara_nlp.solve(system)
        out[name] = (linalg.factorizations()["sparse"] - n0, sol)
    (n_b, sol_b), (n_s, sol_s) = out["between"], out["solved"]
    assert sol_b.converged and sol_s.converged
    assert n_b <= n_s - 5, (n_b, n_s)
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"):
        assert sol_b.outputs[k] == pytest.approx(sol_s.outputs[k], rel=1e-8)
    case = fine.case
    assert ref.between(case) == S.REFINED_START[:3]
    assert ref.between(case.with_overrides({"mesh.strips": 80, "mesh.chord_nodes": 40}, origin="test")) is not None
    assert ref.between(case.with_overrides({"mesh.strips": 160, "mesh.chord_nodes": 80}, origin="test")) is None


def test_an_intermediate_mesh_whose_start_steps_fail_is_solved():
    """``between`` steps that cannot succeed (one Newton iteration to 1e-30): the intermediate 20 x 10 is
    solved instead, and 40 x 20 still reaches the root of the ordinary sequence."""
    import dataclasses
    from samara_nlp.core import StartStep
    fine = _system(40, 20)
    ref = fine.hints.refinement
    impossible = (StartStep("newton", problem="inner", max_iter=1, tol=1e-30, label="cannot converge"),)
    failing = fine.replace(hints=dataclasses.replace(
        fine.hints, refinement=dataclasses.replace(ref, between=lambda case: impossible)))
    sol = samara_nlp.solve(failing)
    assert sol.converged, sol.message
    ordinary = samara_nlp.solve(fine)
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"):
        assert sol.outputs[k] == pytest.approx(ordinary.outputs[k], rel=1e-6)


def test_a_membrane_of_triangles_is_not_lifted():
    s = _system(4, 3, **{"fabric.membrane": "woven"})
    ls, up, down = L.lift(s)
    assert ls is s and np.array_equal(up(s.x0, s.p0), s.x0)
