"""The decelerator's residual is assembled from element kernels, its Jacobian from theirs (issue 30).

Before the switch (commit 98d2b57) the assembled residual was checked against the one flat SX graph it
replaced (r, J, dr/dp, outputs and tables to 1e-12 at 10 x 5, 20 x 10 and every fabric and option).
Here the assembled Jacobian (a constant sparse sum of the element Jacobians) is checked against CasADi's
derivative of the whole residual (the residual's graph expanded into one SX graph and differentiated
whole), at random points near the case's start: the assembly adds the right entries in the right places."""
import casadi as ca
import numpy as np
import pytest

import samara_nlp
from samara_nlp.core.assembly import assemble, ElementGroup

from conftest import CASES

TEST6 = CASES / "decelerator" / "test6.yaml"
WOVEN = {"fabric.membrane": "woven", "outer_unknowns": "spin_cone_roll", "cp_law": "khan_nahon"}
SHEET = {"fabric.membrane": "tension_field", "fabric.weights": "seed", "section.table": "sheldahl_klimas",
         "tip_mass.inertia": "uniform_rod", "tip_mass.crossflow_drag_coefficient": 1.2}


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))


@pytest.mark.parametrize("Nc, Ns, overrides", [(10, 5, {}), (20, 10, {}), (4, 3, WOVEN), (4, 3, SHEET), (1, 2, {})])
def test_assembled_jacobian_is_the_derivative_of_the_assembled_residual(Nc, Ns, overrides):
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns, **overrides})
    s = samara_nlp.build(case)
    flat = s.residual.expand()                           # the whole residual as one SX graph
    x_, p_ = ca.SX.sym("x", s.nx), ca.SX.sym("p", len(s.p_names))
    jac = ca.Function("J", [x_, p_], [ca.jacobian(flat(x_, p_), x_)])
    xs, _ = s.scales()
    rng = np.random.default_rng(Nc * 100 + Ns)
    for _ in range(3):
        x = s.x0 + 1e-3 * xs * rng.standard_normal(s.nx)       # both sides of the smoothed slack switches
        J0, J1 = ca.DM(jac(x, s.p0)), ca.DM(s.jacobian(x, s.p0))
        assert J0.sparsity() == J1.sparsity()
        assert _rel(J0.full(), J1.full()) < 1e-12
        assert _rel(np.asarray(flat(x, s.p0)).ravel(), s.eval_residual(x)) < 1e-12
        # a Newton iteration's residual comes from the kernels' one pass with J: the same bits as r alone
        r_j, nz = s.graph.fast_newton(x, s.p0)
        np.testing.assert_array_equal(r_j, s.eval_residual(x))
        J2 = s.graph.fast_newton.patterns[1].csc(nz)
        np.testing.assert_array_equal(J2.toarray(), J1.full())


def test_assembly_sums_shared_entries():
    """Two elements on overlapping unknowns and rows: r and J are the sums of their contributions."""
    u, d, p = ca.SX.sym("u", 2), ca.SX.sym("d", 1), ca.SX.sym("p", 1)
    k = ca.Function("spring", [u, d, p], [ca.vertcat(1, -1) * d[0] * p[0] * (u[1] - u[0]) ** 3])
    g = ElementGroup(k, np.array([[0, 1], [1, 2]]), np.array([[0, 1], [1, 2]]), np.array([[2.0], [3.0]]))
    x, pp = ca.MX.sym("x", 3), ca.MX.sym("p", 1)
    r, J, r_j = assemble(x, pp, [g], 3)
    f = ca.Function("f", [x, pp], [r, J, r_j])
    xv = np.array([0.1, 0.4, 1.0])
    rv, Jv, rjv = (np.asarray(ca.DM(v)) for v in f(xv, 1.5))
    np.testing.assert_array_equal(rjv, rv)          # the residual from the kernels' one pass with J
    e1, e2 = 2.0 * 1.5 * 0.3 ** 3, 3.0 * 1.5 * 0.6 ** 3
    np.testing.assert_allclose(rv.ravel(), [e1, -e1 + e2, -e2], rtol=1e-14)
    k1, k2 = 3 * 2.0 * 1.5 * 0.3 ** 2, 3 * 3.0 * 1.5 * 0.6 ** 2
    np.testing.assert_allclose(Jv, [[-k1, k1, 0], [k1, -k1 - k2, k2], [0, k2, -k2]], rtol=1e-14)
