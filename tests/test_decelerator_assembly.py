"""The decelerator's residual assembled from element kernels is the flat graph's function (issue 30).

The element assembly (models/decelerator/components.py, samara_nlp/core/assembly.py) must be the same
function with the same exact Jacobian as the one flat SX graph it replaces: compared at random points
near the case's start, at the seed's mesh, at 20 x 10 and for every fabric and option at a small mesh."""
import casadi as ca
import numpy as np
import pytest

import samara_nlp
from samara_nlp.models.decelerator.model import assembled_template, template

from conftest import CASES

TEST6 = CASES / "decelerator" / "test6.yaml"
OPTION_SETS = [
    {},
    {"fabric.membrane": "woven", "outer_unknowns": "spin_cone_roll", "cp_law": "khan_nahon"},
    {"fabric.membrane": "tension_field", "fabric.weights": "seed", "section.table": "sheldahl_klimas",
     "tip_mass.inertia": "uniform_rod", "tip_mass.crossflow_drag_coefficient": 1.2},
]


def _pair(Nc, Ns, overrides):
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns, **overrides})
    o = case.options
    args = (Nc, Ns, o["cp_law"], o["outer_unknowns"], o["section.table"], o["fabric.weights"],
            o["fabric.membrane"], o["tip_mass.inertia"])
    return samara_nlp.build(case), template(*args), assembled_template(*args)


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))


@pytest.mark.parametrize("Nc, Ns, overrides", [(10, 5, {}), (20, 10, {}), (4, 3, OPTION_SETS[1]),
                                               (4, 3, OPTION_SETS[2]), (1, 2, {})])
def test_assembled_residual_and_jacobian_are_the_flat_graphs(Nc, Ns, overrides):
    case_system, flat, assembled = _pair(Nc, Ns, overrides)
    assert assembled.x_names == flat.x_names and assembled.r_names == flat.r_names
    assert assembled.y_names == flat.y_names and assembled.p_names == flat.p_names
    xs, _ = case_system.scales()
    rng = np.random.default_rng(Nc * 100 + Ns)
    p = case_system.p0
    for _ in range(3):
        # strains of order 1e-3: both sides of the smoothed slack switches are sampled
        x = case_system.x0 + 1e-3 * xs * rng.standard_normal(case_system.nx)
        r0, r1 = (np.asarray(s.residual(x, p), float).ravel() for s in (flat, assembled))
        assert _rel(r0, r1) < 1e-12
        J0, J1 = ca.DM(flat.jacobian(x, p)), ca.DM(assembled.jacobian(x, p))
        assert J0.sparsity() == J1.sparsity()
        assert _rel(J0.full(), J1.full()) < 1e-12
        y0, y1 = (np.asarray(s.outputs(x, p), float).ravel() for s in (flat, assembled))
        np.testing.assert_allclose(y1, y0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(assembled.profiles(x, p)), np.asarray(flat.profiles(x, p)),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(assembled.table("nodes", x, p), flat.table("nodes", x, p), rtol=0, atol=0)
        xs0, rs0 = flat.scales(p)
        xs1, rs1 = assembled.scales(p)
        np.testing.assert_allclose(xs1, xs0, rtol=1e-14)
        np.testing.assert_allclose(rs1, rs0, rtol=1e-14)


def test_assembled_parameter_jacobian_is_the_flat_graphs():
    case_system, flat, assembled = _pair(4, 3, OPTION_SETS[2])
    x = case_system.x0 + 1e-3 * case_system.scales()[0] * np.random.default_rng(3).standard_normal(case_system.nx)
    Jp0, Jp1 = (ca.DM(s.jacobian_p(x, case_system.p0)).full() for s in (flat, assembled))
    assert _rel(Jp0, Jp1) < 1e-12
