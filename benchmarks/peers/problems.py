"""The benchmark problems in three forms: CasADi (this engine), NumPy (bice), Fortran (AUTO-07p).

Each problem: n, parameter range, start, step settings, exact special points.
"""
from __future__ import annotations

import math

import numpy as np

BRATU_N = 100
LAMBDA_STAR = 3.513830719125162  # continuous Bratu fold (Boyd 1986; Mohsen 2014)


def cstr_exact_folds():
    """Exact folds of the `ab` CSTR: u2 roots of 3 u2^2 - 14 u2 + 14 = 0, D = 3 u2 / ((14 - 3 u2) e^u2)."""
    u2 = np.array([(14 - math.sqrt(28)) / 6, (14 + math.sqrt(28)) / 6])
    return list(3 * u2 / ((14 - 3 * u2) * np.exp(u2)))


def bratu_discrete_fold(N=BRATU_N, digits=40):
    """The fold of the N-point finite-difference Bratu problem to ~30 digits, independently of the engine.

    Shooting on the recurrence u_{i+1} = 2 u_i - u_{i-1} - h^2 lam e^{u_i}, u_0 = 0,
    u_1 = a: the discrete problem is g(a, lam) = u_{N+1} = 0, and its fold is where
    also dg/da = 0 (the linearised recurrence v_0 = 0, v_1 = 1 ends at 0). Solved
    with mpmath's multidimensional findroot in high precision.
    """
    import mpmath as mp
    mp.mp.dps = digits
    h2 = mp.mpf(1) / (N + 1) ** 2

    def g(a, lam):
        um, u = mp.mpf(0), a
        vm, v = mp.mpf(0), mp.mpf(1)
        for _ in range(N):
            e = mp.e ** u
            un = 2 * u - um - h2 * lam * e
            vn = 2 * v - vm - h2 * lam * e * v
            um, u, vm, v = u, un, v, vn
        return [u, v]

    theta = 4.798714560  # continuous fold: u(x) = -2 ln(cosh((x - 1/2) theta / 2) / cosh(theta / 4))
    x1 = 1.0 / (N + 1)
    a0 = -2 * math.log(math.cosh((x1 - 0.5) * theta / 2) / math.cosh(theta / 4))
    sol = mp.findroot(lambda a, lam: g(a, lam), (mp.mpf(a0), mp.mpf(LAMBDA_STAR)), tol=mp.mpf(10) ** (-digits + 8))
    return float(sol[1])


def cstr_exact_hopf():
    """The Hopf point of the `ab` CSTR in closed form: trace J = 0 on the branch u1 = (1 + beta) u2 / B gives
    B u1^2 - (B + beta + 1) u1 + (2 + beta) = 0; the root with det J > 0 is the Hopf point (the other has
    det J < 0: a neutral saddle); D = u1 / ((1 - u1) e^u2)."""
    B, beta = 14.0, 2.0
    out = []
    for u1 in np.roots([B, -(B + beta + 1), 2 + beta]):
        u2 = B * u1 / (1 + beta)
        D = u1 / ((1 - u1) * math.exp(u2))
        E = D * math.exp(u2)
        det = (-1 - E) * (-1 - beta + B * u1) - u1 * (-B * E)
        if det > 0:
            out.append(float(D))
    return out


PROBLEMS = {
    "cstr_ab": dict(n=2, p0=0.0, p_min=0.0, p_max=0.15, x0=[0.0, 0.0], ds=0.01, ds_min=1e-3, ds_max=0.1,
                    max_steps=200, kind="fold", title="CSTR (AUTO demo `ab`), 2 folds"),
    "bratu100": dict(n=BRATU_N, p0=0.0, p_min=0.0, p_max=4.0, x0=[0.0] * BRATU_N, ds=0.1, ds_min=1e-4,
                     ds_max=0.5, max_steps=60, bice_max_steps=400, kind="fold", title=f"Bratu FD N={BRATU_N}, fold"),
    "pitchfork2d": dict(n=2, p0=-0.5, p_min=-0.5, p_max=0.5, x0=[0.0, 0.125], ds=0.01, ds_min=1e-4, ds_max=0.1,
                        max_steps=200, kind="branch_point", title="pitchfork on a curved branch in 2-D, branch point"),
    "cstr_hopf": dict(n=2, p0=0.0, p_min=0.0, p_max=0.15, x0=[0.0, 0.0], ds=0.01, ds_min=1e-3, ds_max=0.1,
                      max_steps=200, kind="hopf", title="CSTR (AUTO demo `ab`), Hopf point"),
    "brusselator": dict(n=2, p0=1.0, p_min=1.0, p_max=3.0, x0=[1.0, 1.0], ds=0.01, ds_min=1e-3, ds_max=0.1,
                        max_steps=200, kind="hopf", title="Brusselator (A = 1) in B, Hopf point at B = 1 + A^2"),
}


def exact(name):
    if name == "cstr_ab":
        return cstr_exact_folds()
    if name == "bratu100":
        return [bratu_discrete_fold()]
    if name == "pitchfork2d":
        return [0.0]
    if name == "cstr_hopf":
        return cstr_exact_hopf()
    if name == "brusselator":
        return [2.0]
    raise KeyError(name)


# ---------------------------------------------------------------- CasADi

def casadi_function(name):
    import casadi as ca
    p = ca.SX.sym("p")
    if name in ("cstr_ab", "cstr_hopf"):
        u = ca.SX.sym("u", 2)
        E = ca.exp(u[1])
        r = ca.vertcat(-u[0] + p * (1 - u[0]) * E, -u[1] + p * 14.0 * (1 - u[0]) * E - 2.0 * u[1])
    elif name == "bratu100":
        N = BRATU_N
        u = ca.SX.sym("u", N)
        r = ca.vertcat(0, u[:-1]) - 2 * u + ca.vertcat(u[1:], 0) + p * ca.exp(u) / (N + 1) ** 2
    elif name == "pitchfork2d":
        u = ca.SX.sym("u", 2)
        r = ca.vertcat(p * u[0] - u[0] * u[1], -u[1] + u[0] ** 2 + 0.5 * p ** 2)
    elif name == "brusselator":
        u = ca.SX.sym("u", 2)
        r = ca.vertcat(1 - (p + 1) * u[0] + u[0] ** 2 * u[1], p * u[0] - u[0] ** 2 * u[1])
    else:
        raise KeyError(name)
    return ca.Function(name, [u, p], [r])


# ---------------------------------------------------------------- NumPy (rhs and exact Jacobian)

def numpy_functions(name):
    if name == "brusselator":
        def rhs(u, p):
            return np.array([1 - (p + 1) * u[0] + u[0] ** 2 * u[1], p * u[0] - u[0] ** 2 * u[1]])

        def jac(u, p):
            return np.array([[-(p + 1) + 2 * u[0] * u[1], u[0] ** 2], [p - 2 * u[0] * u[1], -u[0] ** 2]])
        return rhs, jac
    if name in ("cstr_ab", "cstr_hopf"):
        def rhs(u, p):
            E = np.exp(u[1])
            return np.array([-u[0] + p * (1 - u[0]) * E, -u[1] + p * 14.0 * (1 - u[0]) * E - 2.0 * u[1]])

        def jac(u, p):
            E = np.exp(u[1])
            return np.array([[-1 - p * E, p * (1 - u[0]) * E],
                             [-14.0 * p * E, -1 + 14.0 * p * (1 - u[0]) * E - 2.0]])
    elif name == "bratu100":
        N = BRATU_N
        h2 = 1.0 / (N + 1) ** 2

        def rhs(u, p):
            r = -2 * u + p * h2 * np.exp(u)
            r[1:] += u[:-1]
            r[:-1] += u[1:]
            return r

        def jac(u, p):
            J = np.diag(-2 + p * h2 * np.exp(u))
            J += np.diag(np.ones(N - 1), 1) + np.diag(np.ones(N - 1), -1)
            return J
    elif name == "pitchfork2d":
        def rhs(u, p):
            return np.array([p * u[0] - u[0] * u[1], -u[1] + u[0] ** 2 + 0.5 * p ** 2])

        def jac(u, p):
            return np.array([[p - u[1], -u[0]], [2 * u[0], -1.0]])
    else:
        raise KeyError(name)
    return rhs, jac


# ---------------------------------------------------------------- Fortran (AUTO-07p)

_STUBS = """
SUBROUTINE BCND
END SUBROUTINE BCND
SUBROUTINE ICND
END SUBROUTINE ICND
SUBROUTINE FOPT
END SUBROUTINE FOPT
SUBROUTINE PVLS
END SUBROUTINE PVLS
"""

_HEAD = """SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
"""


def fortran_source(name):
    if name == "brusselator":
        body = """  F(1)=1.0D0-(PAR(1)+1.0D0)*U(1)+U(1)**2*U(2)
  F(2)=PAR(1)*U(1)-U(1)**2*U(2)
  IF(IJAC.EQ.0)RETURN
  DFDU(1,1)=-(PAR(1)+1.0D0)+2.0D0*U(1)*U(2)
  DFDU(1,2)=U(1)**2
  DFDU(2,1)=PAR(1)-2.0D0*U(1)*U(2)
  DFDU(2,2)=-U(1)**2
  IF(IJAC.EQ.1)RETURN
  DFDP(1,1)=-U(1)
  DFDP(2,1)=U(1)
END SUBROUTINE FUNC
"""
        start = "  PAR(1)=1.0D0\n  U(1)=1.0D0\n  U(2)=1.0D0\n"
    elif name in ("cstr_ab", "cstr_hopf"):
        body = """  DOUBLE PRECISION E
  E=EXP(U(2))
  F(1)=-U(1)+PAR(1)*(1-U(1))*E
  F(2)=-U(2)+PAR(1)*14.0D0*(1-U(1))*E-2.0D0*U(2)
  IF(IJAC.EQ.0)RETURN
  DFDU(1,1)=-1-PAR(1)*E
  DFDU(1,2)=PAR(1)*(1-U(1))*E
  DFDU(2,1)=-14.0D0*PAR(1)*E
  DFDU(2,2)=-1+14.0D0*PAR(1)*(1-U(1))*E-2.0D0
  IF(IJAC.EQ.1)RETURN
  DFDP(1,1)=(1-U(1))*E
  DFDP(2,1)=14.0D0*(1-U(1))*E
END SUBROUTINE FUNC
"""
        start = "  PAR(1)=0.0D0\n  U(1)=0.0D0\n  U(2)=0.0D0\n"
    elif name == "bratu100":
        body = """  INTEGER I
  DOUBLE PRECISION H2, UL, UR
  H2=1.0D0/(NDIM+1)**2
  DO I=1,NDIM
    UL=0.0D0
    UR=0.0D0
    IF(I.GT.1)UL=U(I-1)
    IF(I.LT.NDIM)UR=U(I+1)
    F(I)=UL-2.0D0*U(I)+UR+H2*PAR(1)*EXP(U(I))
  END DO
  IF(IJAC.EQ.0)RETURN
  DFDU(:,:)=0.0D0
  DO I=1,NDIM
    DFDU(I,I)=-2.0D0+H2*PAR(1)*EXP(U(I))
    IF(I.GT.1)DFDU(I,I-1)=1.0D0
    IF(I.LT.NDIM)DFDU(I,I+1)=1.0D0
  END DO
  IF(IJAC.EQ.1)RETURN
  DO I=1,NDIM
    DFDP(I,1)=H2*EXP(U(I))
  END DO
END SUBROUTINE FUNC
"""
        start = "  PAR(1)=0.0D0\n  U(:)=0.0D0\n"
    elif name == "pitchfork2d":
        body = """  F(1)=PAR(1)*U(1)-U(1)*U(2)
  F(2)=-U(2)+U(1)**2+0.5D0*PAR(1)**2
  IF(IJAC.EQ.0)RETURN
  DFDU(1,1)=PAR(1)-U(2)
  DFDU(1,2)=-U(1)
  DFDU(2,1)=2.0D0*U(1)
  DFDU(2,2)=-1.0D0
  IF(IJAC.EQ.1)RETURN
  DFDP(1,1)=U(1)
  DFDP(2,1)=PAR(1)
END SUBROUTINE FUNC
"""
        start = "  PAR(1)=-0.5D0\n  U(1)=0.0D0\n  U(2)=0.125D0\n"
    else:
        raise KeyError(name)
    stpnt = ("SUBROUTINE STPNT(NDIM,U,PAR,T)\n  IMPLICIT NONE\n  INTEGER, INTENT(IN) :: NDIM\n"
             "  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM),PAR(*)\n  DOUBLE PRECISION, INTENT(IN) :: T\n"
             + start + "END SUBROUTINE STPNT\n")
    return _HEAD + body + stpnt + _STUBS
