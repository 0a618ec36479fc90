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
from samara_nlp.core.assembly import ElementGroup, Frame, assemble, spread_jacobian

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


def _rotation():
    g, p = ca.SX.sym("g", 2), ca.SX.sym("p", 1)
    c, s_ = ca.cos(g[0] * p[0]), ca.sin(g[0] * p[0])
    R = ca.vertcat(ca.horzcat(c, -s_, 0), ca.horzcat(s_ * ca.cos(g[1]), c * ca.cos(g[1]), -ca.sin(g[1])),
                   ca.horzcat(s_ * ca.sin(g[1]), c * ca.sin(g[1]), ca.cos(g[1])))
    return ca.Function("R", [g, p], [R])


def test_contributions_resolved_once_per_point_equal_those_resolved_per_element():
    """Springs between three points (unknowns 0..8) whose forces are in body axes, rotated by R(x[9:11]):
    summed per point and resolved once (``frame``) against each element's force rotated by itself."""
    u, d, p = ca.SX.sym("u", 6), ca.SX.sym("d", 1), ca.SX.sym("p", 1)
    f = d[0] * (u[3:6] - u[0:3]) * ca.norm_2(u[3:6] - u[0:3])
    body = ca.Function("spring", [u, d, p], [ca.vertcat(f, -f)])
    g = ca.SX.sym("g", 2)
    R = _rotation()(g, p)
    rotated = ca.Function("spring_rot", [ca.vertcat(u, g), d, p], [ca.vertcat(ca.mtimes(R, f), ca.mtimes(R, -f))])
    dofs = np.array([[0, 1, 2, 3, 4, 5], [3, 4, 5, 6, 7, 8], [0, 1, 2, 6, 7, 8]])
    rows = dofs.copy()
    data = np.array([[2.0], [3.0], [0.5]])
    frame = Frame(_rotation(), np.array([9, 10]))
    x, pp = ca.MX.sym("x", 11), ca.MX.sym("p", 1)
    a = ca.Function("a", [x, pp], list(assemble(x, pp, [ElementGroup(body, dofs, rows, data, frame)], 11)))
    b = ca.Function("b", [x, pp], list(assemble(
        x, pp, [ElementGroup(rotated, np.hstack([dofs, np.tile([9, 10], (3, 1))]), rows, data)], 11)))
    xv = np.random.default_rng(3).standard_normal(11)
    ra, Ja, rja = (np.asarray(ca.DM(v)) for v in a(xv, 0.7))
    rb, Jb, _ = (np.asarray(ca.DM(v)) for v in b(xv, 0.7))
    np.testing.assert_allclose(ra, rb, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(rja, ra)
    np.testing.assert_allclose(Ja, Jb, rtol=0, atol=1e-13)
    xs, ps = ca.SX.sym("x", 11), ca.SX.sym("p", 1)
    Jd = ca.Function("J", [xs, ps], [ca.jacobian(a(xs, ps)[0], xs)])(xv, 0.7)
    np.testing.assert_allclose(Ja, np.asarray(Jd), rtol=0, atol=1e-13)      # the derivative of r itself
    assert not np.any(Ja[9:, :]) and np.all(Ja[0:9, 9]) and np.any(Ja[0:9, 10])    # the frame's columns


def test_spread_contributions_and_their_jacobian():
    """An element whose kernel returns two resultants spread to its rows by a constant matrix: r and J are
    those of the kernel written out row by row."""
    u, d, p = ca.SX.sym("u", 3), ca.SX.sym("d", 1), ca.SX.sym("p", 1)
    q = ca.vertcat(u[0] * u[1] * d[0], ca.sin(u[2]) + p[0] * u[0])
    D = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, -4.0], [0.0, 0.0]])
    k_q = ca.Function("two", [u, d, p], [q])
    k_full = ca.Function("rows", [u, d, p], [ca.mtimes(ca.DM(D), q)])
    dofs, rows = np.array([[0, 1, 2], [2, 3, 4]]), np.array([[0, 1, 2, 3], [2, 3, 4, 5]])
    data = np.array([[1.5], [-0.5]])
    x, pp = ca.MX.sym("x", 5), ca.MX.sym("p", 1)
    a = ca.Function("a", [x, pp], list(assemble(x, pp, [ElementGroup(k_q, dofs, rows, data, spread=D)], 6)))
    b = ca.Function("b", [x, pp], list(assemble(x, pp, [ElementGroup(k_full, dofs, rows, data)], 6)))
    xv = np.array([0.3, -0.7, 1.1, 0.4, 2.0])
    for va, vb in zip(a(xv, 0.9), b(xv, 0.9)):
        np.testing.assert_allclose(np.asarray(ca.DM(va)), np.asarray(ca.DM(vb)), rtol=0, atol=1e-14)
    J = ca.jacobian(ca.mtimes(ca.DM(D), q), u)
    L, jr, jc = spread_jacobian(D, *map(np.asarray, ca.jacobian(q, u).sparsity().get_triplet()))
    assert sorted(zip(jr.tolist(), jc.tolist())) == sorted(zip(*J.sparsity().get_triplet()))


def test_strip_loads_from_two_resultants_are_the_nodal_loads():
    """A strip's nodal loads spread from its two resultants equal the loads node by node (the normal load
    lumped by the shares with its resultant at the c.p., the in-plane load by the weights) at 10 x 5."""
    from samara_nlp.models.decelerator import components as C
    from samara_nlp.models.decelerator.structure import Frame as Rotation

    s = samara_nlp.build(samara_nlp.load_case(TEST6))
    st = s.info["structure"]
    kinds = ("node",) * st.Ns + ("node",) * 4
    u = ca.SX.sym("u", 3 * len(kinds))
    g, p = ca.SX.sym("g", 6), ca.SX.sym("p", len(st.p_names))
    P = C.Params(st, p)
    fr = Rotation(g, st.outer)
    pts = [u[3 * i:3 * i + 3] for i in range(len(kinds))]
    forces, _, _, (G, H) = C._strip_physics(st, P, pts, fr, 2)
    f = ca.Function("f", [u, g, p], [ca.vertcat(*forces), ca.mtimes(ca.DM(C.strip_spread(st)), ca.vertcat(G, H))])
    rng = np.random.default_rng(5)
    xs, _ = s.scales()
    for _ in range(3):
        x = s.x0 + 1e-2 * xs * rng.standard_normal(s.nx)
        uv = x[6:6 + 3 * len(kinds)]
        node_by_node, spread = (np.asarray(v).ravel() for v in f(uv, x[-6:], s.p0))
        np.testing.assert_allclose(spread, node_by_node, rtol=1e-12, atol=1e-12 * np.max(np.abs(node_by_node)))


@pytest.mark.parametrize("overrides", [{}, WOVEN, SHEET])
def test_every_elements_indices_are_its_own(monkeypatch, overrides):
    """The element groups' dofs, rows and data, made for all elements of a kind at once, are each
    element's own (``PointKernel.element``, one at a time): every group of the model, its outputs and
    strains, and the lifted cords."""
    import importlib

    comp = importlib.import_module("samara_nlp.models.decelerator.components")
    lifted = importlib.import_module("samara_nlp.models.decelerator.lifted")
    real, seen = comp.PointKernel.elements, []

    def checked(self, st, points, data):
        dofs, rows, dat = real(self, st, points, data)
        one = [self.element(st, pts, d) for pts, d in zip(points, data)]
        np.testing.assert_array_equal(dofs, np.array([o[0] for o in one], int))
        np.testing.assert_array_equal(rows, np.array([o[1] for o in one], int).reshape(len(one), -1))
        np.testing.assert_array_equal(dat, np.array([o[2] for o in one], float).reshape(len(one), -1))
        seen.append(self.kinds)
        return dofs, rows, dat

    monkeypatch.setattr(comp.PointKernel, "elements", checked)
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 5, "mesh.chord_nodes": 4, **overrides})
    st = samara_nlp.build(case).info["structure"]
    for g in comp.element_groups(st) + comp.strip_table_groups(st) + comp.segment_strain_groups(st, "chord"):
        assert g.dofs.shape[0] == g.rows.shape[0] == g.data.shape[0] == g.size
    if st.membrane == "cord_net":
        lifted._lifted_groups(st)
    kinds = {k for ks in seen for k in ks}
    assert {"node", "root", "tip"} <= kinds, kinds
