"""The dynamics engine: DynamicSystem, simulate, eigenvalues of equilibria, Hopf points.

Textbook systems with known answers: the Brusselator (Hopf at B = 1 + A^2,
omega = A), its DAE form (the same Hopf point through a mass matrix), the
Hopf normal form (mu = 0, omega given), a neutral saddle and a fold that
must not be reported as Hopf points, a finite-time blow-up.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from samara_nlp import solve
from samara_nlp.continuation import trace
from samara_nlp.continuation.systems import continue_parameter
from samara_nlp.core.dynamics import DynamicSystem, column_name
from samara_nlp.numerics.spectrum import eigenvalues, hopf_test
from samara_nlp.simulate import SimulationError, simulate


def brusselator(dae=False, A=1.0, B=1.5):
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 2)
    a, b = p[0], p[1]
    if dae:     # w = x^2 y as an algebraic unknown: the same dynamics, a singular mass matrix
        z = ca.SX.sym("z")
        f = ca.vertcat(a - (b + 1) * x[0] + z, b * x[0] - z)
        return DynamicSystem("bruss_dae", x, p, f, z=z, g=z - x[0] ** 2 * x[1], xd_names=["u", "v"],
                             z_names=["w"], g_names=["w_def"], p_names=["A", "B"], p0=[A, B], initial=[1, 1],
                             guess=[1.2, 1.3, 1.0], units={"u": "mol/m^3", "w": "mol/m^3"})
    f = ca.vertcat(a - (b + 1) * x[0] + x[0] ** 2 * x[1], b * x[0] - x[0] ** 2 * x[1])
    return DynamicSystem("bruss", x, p, f, xd_names=["u", "v"], p_names=["A", "B"], p0=[A, B], initial=[1, 1],
                         guess=[1.2, 1.3], units={"u": "mol/m^3"})


def brusselator_F(A):
    X, b = ca.SX.sym("x", 2), ca.SX.sym("b")
    return ca.Function("F", [X, b], [ca.vertcat(A - (b + 1) * X[0] + X[0] ** 2 * X[1], b * X[0] - X[0] ** 2 * X[1])])


# ----------------------------------------------------------------------------- DynamicSystem
def test_equilibrium_is_derived_with_names_mass_and_backlink():
    ds = brusselator(dae=True)
    eq = ds.equilibrium()
    assert eq.x_names == ["u", "v", "w"]
    assert eq.r_names == ["d/dt u", "d/dt v", "w_def"]
    assert eq.dynamics is ds
    assert list(ds.mass) == [1.0, 1.0, 0.0]
    assert ds.method == "idas" and brusselator().method == "cvodes"
    # one graph per structure: a second derivation and a copy with new numbers share it
    assert ds.equilibrium().graph is eq.graph
    assert ds.replace(p0=[2.0, 3.0]).equilibrium().graph is eq.graph
    r = eq.eval_residual([1.0, 1.5, 1.5])
    assert np.allclose(r, 0.0)


def test_integrator_is_built_once_per_structure_and_options():
    ds = brusselator()
    F1 = ds.integrator()
    assert ds.replace(p0=[2.0, 7.0]).integrator() is F1         # a new parameter value: the same integrator
    assert ds.integrator(rtol=1e-6) is not F1                  # other options: another one
    simulate(ds, 1.0)
    simulate(ds.replace(p0=[1.2, 1.1]), 3.0)
    assert ds.integrator() is F1


def test_column_names_carry_units():
    assert column_name("sink_rate", "m/s") == "sink_rate_m_s"
    assert column_name("sink_rate_m_s", "m/s") == "sink_rate_m_s"
    assert column_name("spin_rate", "rad/s") == "spin_rate_rad_s"
    assert column_name("cone_angle", "rad") == "cone_angle_rad"
    assert column_name("count", "") == "count"


# ----------------------------------------------------------------------------- simulate
@pytest.mark.parametrize("dae", [False, True])
def test_stable_brusselator_settles_on_its_equilibrium(dae):
    ds = brusselator(dae=dae, A=1.0, B=1.5)        # B < 1 + A^2: a stable focus at (A, B/A)
    tb = simulate(ds, 60.0, n_out=300, rtol=1e-10, atol=1e-10)
    assert tb.attrs["status"] == "completed"
    assert tb.attrs["method"] == ("IdasInterface" if dae else "CvodesInterface")
    assert list(tb.columns[:3]) == ["t_s", "u_mol_m3", "v"]
    assert tb["t_s"].iloc[-1] == pytest.approx(60.0)
    assert len(tb) == 301
    sol = solve(ds.equilibrium())
    assert sol.converged and sol.stable
    # the decay rate of the focus is -1/4: after 60 s the distance is ~ e^-15
    assert abs(tb["u_mol_m3"].iloc[-1] - sol.x["u"]) < 1e-5
    assert abs(tb["v"].iloc[-1] - sol.x["v"]) < 1e-5
    if dae:
        assert np.allclose(tb["w_mol_m3"], tb["u_mol_m3"] ** 2 * tb["v"], atol=1e-8)


def test_fd_jacobian_integrator_gives_the_same_trajectory():
    ds = brusselator(A=1.0, B=2.5)                 # beyond the Hopf point: a limit cycle
    a = simulate(ds, 20.0, n_out=100, rtol=1e-10, atol=1e-10)
    b = simulate(ds, 20.0, n_out=100, rtol=1e-10, atol=1e-10, jacobian="fd")
    assert b.attrs["jacobian"] == "fd"
    assert np.max(np.abs(a["u_mol_m3"] - b["u_mol_m3"])) < 1e-6


def test_progress_and_interrupt_keep_what_was_computed():
    ds = brusselator()
    seen = []

    def progress(t, t_end):
        seen.append(t)
        if len(seen) == 3:
            raise KeyboardInterrupt

    tb = simulate(ds, 10.0, n_out=100, progress=progress)
    assert tb.attrs["status"] == "interrupted"
    assert len(tb) == 31 and tb["t_s"].iloc[-1] == pytest.approx(3.0)
    assert seen == pytest.approx([1.0, 2.0, 3.0])


def test_integrator_failure_is_reported_with_the_points_before_it():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    ds = DynamicSystem("blowup", x, p, p * x ** 2, xd_names=["x"], p_names=["k"], p0=[1.0], initial=[1.0])
    tb = simulate(ds, 2.0, n_out=20, max_num_steps=2000)           # x = 1 / (1 - t): infinite at t = 1
    assert tb.attrs["status"] == "failed"
    assert "failed between t = 0.9 s and 1 s" in tb.attrs["message"]
    assert tb["t_s"].iloc[-1] == pytest.approx(0.9)
    assert tb["x"].iloc[-1] == pytest.approx(10.0, rel=1e-4)   # near the blow-up


def test_bad_arguments_raise_simulation_errors():
    ds = brusselator()
    with pytest.raises(SimulationError, match="positive number of seconds"):
        simulate(ds, -1.0)
    with pytest.raises(SimulationError, match="x0 has 3 entries"):
        simulate(ds, 1.0, x0=[1, 2, 3])


# ----------------------------------------------------------------------------- eigenvalues
def test_solve_reports_the_spectrum_only_for_systems_with_dynamics():
    ds = brusselator(A=1.0, B=2.5)
    sol = solve(ds.equilibrium())
    assert sol.converged and sol.stable is False and sol.n_unstable == 2
    lam = 0.5 * (2.5 - 2.0) + 1j * np.sqrt(1.0 - 0.25 * 0.5 ** 2)   # trace/2 +- i sqrt(det - trace^2/4)
    assert np.allclose(sorted(sol.eigenvalues, key=lambda e: e.imag), [np.conj(lam), lam])
    eq = ds.equilibrium()
    plain = eq.replace()
    plain.dynamics = None
    assert solve(plain).eigenvalues is None


def test_reduced_spectrum_of_a_dae_equals_the_ode_spectrum():
    ode, dae = brusselator(A=1.3, B=2.0), brusselator(dae=True, A=1.3, B=2.0)
    e1 = np.sort_complex(solve(ode.equilibrium()).eigenvalues)
    e2 = np.sort_complex(solve(dae.equilibrium()).eigenvalues)
    assert np.allclose(e1, e2)
    assert e2.size == 2                       # the algebraic unknown has no (finite) eigenvalue


def test_hopf_test_function_changes_sign_only_for_a_complex_crossing():
    assert hopf_test([-1 + 2j, -1 - 2j]) < 0 < hopf_test([1 + 2j, 1 - 2j])
    assert hopf_test([-1.0, -3.0]) * hopf_test([1.0, -3.0]) > 0          # a real crossing: no sign change
    assert hopf_test([-0.1 + 1j, -0.1 - 1j, -5.0]) < 0
    J = np.array([[0.0, 1.0, 0.0], [-4.0, 0.2, 0.0], [0.0, 0.0, -1.0]])
    assert np.allclose(np.sort_complex(eigenvalues(J, [1, 1, 1])), np.sort_complex(np.linalg.eigvals(J)))
    with pytest.raises(ValueError, match="diagonal"):
        eigenvalues(J, np.ones((3, 3)))


# ----------------------------------------------------------------------------- Hopf points
@pytest.mark.parametrize("A", [1.0, 2.0, 0.7])
def test_brusselator_hopf_point_to_1e8(A):
    br = trace(brusselator_F(A), [A, 1.0 / A], 1.0, 0.5, 2.0 + A * A, stability="eigenvalues", ds=0.05)
    hopf = br.hopf_points
    assert len(hopf) == 1 and not br.folds and not br.branch_points
    h = hopf[0]
    assert h.located
    assert abs(h.p - (1.0 + A * A)) < 1e-8
    assert abs(h.extra["omega"] - A) < 1e-8
    assert np.allclose(h.x, [A, (1 + A * A) / A], atol=1e-8)
    assert "hopf" in set(br.points["label"])
    before = br.points[br.points["p"] < h.p - 1e-6]
    after = br.points[br.points["p"] > h.p + 1e-6]
    assert before["stable"].all() and not after["stable"].any()
    assert set(after["n_unstable"]) == {2}


@pytest.mark.parametrize("omega", [1.0, 3.5])
def test_hopf_normal_form_to_1e8(omega):
    X, mu = ca.SX.sym("x", 2), ca.SX.sym("mu")
    r2 = X[0] ** 2 + X[1] ** 2
    F = ca.Function("F", [X, mu], [ca.vertcat(mu * X[0] - omega * X[1] - X[0] * r2,
                                               omega * X[0] + mu * X[1] - X[1] * r2)])
    br = trace(F, [0.0, 0.0], -0.37, -0.37, 0.41, stability="eigenvalues", ds=0.05)
    (h,) = br.hopf_points
    assert abs(h.p) < 1e-8 and abs(h.extra["omega"] - omega) < 1e-8
    assert h.extra["period"] == pytest.approx(2 * np.pi / omega)


def test_hopf_point_through_a_mass_matrix():
    br, _ = continue_parameter(brusselator(dae=True, A=1.0, B=1.5).equilibrium(), "B", 3.0)
    (h,) = br.hopf_points
    assert abs(h.p - 2.0) < 1e-8 and abs(h.extra["omega"] - 1.0) < 1e-8
    assert {"stable", "n_unstable", "hopf_test"} <= set(br.points.columns)
    # without the mass matrix the algebraic row would be taken as a fast state: another spectrum
    F = ca.Function("F", [ca.SX.sym("x", 3), ca.SX.sym("t")], [ca.SX.zeros(3)])
    with pytest.raises(ValueError, match="stability='eigenvalues' only"):
        trace(F, [0, 0, 0], 0.0, 0.0, 1.0, mass=[1, 1, 0])


def test_neutral_saddle_and_fold_are_not_hopf_points():
    X, mu = ca.SX.sym("x", 2), ca.SX.sym("mu")
    # eigenvalues 1 and mu - 1: their sum crosses zero at mu = 0 with both real (a neutral saddle)
    F = ca.Function("F", [X, mu], [ca.vertcat(X[0], (mu - 1) * X[1])])
    br = trace(F, [0.0, 0.0], -0.5, -0.5, 0.5, stability="eigenvalues", ds=0.05)
    assert br.special_points == []
    # a fold (x' = mu - x^2) beside a stable direction: eigenvalues -2x and -1, reported as a fold only
    G = ca.Function("G", [X, mu], [ca.vertcat(mu - X[0] ** 2, -X[1])])
    br = trace(G, [1.0, 0.0], 1.0, -1.0, 1.0, direction=-1, stability="eigenvalues", ds=0.05)
    assert [s.kind for s in br.special_points] == ["fold"]


def test_a_dae_that_cannot_leave_its_release_at_rest_says_so(cli, tmp_path):
    """A41 with the quasi-steady inflow (a DAE) fails at t = 0 from rest (IDA_CONV_FAIL: momentum theory's
    balance has no slope at V = v_i = 0); the failure says the algebraic states could not be followed from
    the release at rest and what starts. Released at 0.05 m/s it runs."""
    from conftest import CASES

    a41 = CASES / "samara_drop" / "A41.yaml"
    rest = cli("simulate", a41, "--set", "inflow=quasi_steady", "--t-end", "0.2 s", "--out", tmp_path / "r.csv")
    assert rest.returncode == 3
    assert "could not be followed from the release at rest" in rest.stderr
    moving = cli("simulate", a41, "--set", "inflow=quasi_steady", "--set", "release.sink_rate=0.05 m/s",
                 "--t-end", "0.2 s", "--out", tmp_path / "m.csv")
    assert moving.returncode == 0, moving.stderr
