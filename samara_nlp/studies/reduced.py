"""A function of the design (or of fitted parameters) evaluated in Python, with its exact Jacobian, as
IPOPT sees it: what the reduced-space optimiser and the calibration give CasADi.

``values(z)`` returns the outputs (1-D arrays of the declared sizes), ``jacobians(z)`` their Jacobians
(``size x n`` each), both at a design where the model's equilibrium was solved inside; CasADi's finite
differences stay off.
"""
from __future__ import annotations

import casadi as ca
import numpy as np


class ReducedFunction(ca.Callback):
    def __init__(self, name: str, n: int, sizes, values, jacobians):
        ca.Callback.__init__(self)
        self.n, self.sizes, self.values, self.jacobians = int(n), [int(k) for k in sizes], values, jacobians
        self._jac = None
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return len(self.sizes)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.sizes[i], 1)

    def eval(self, arg):
        out = self.values(np.asarray(arg[0], float).reshape(-1))
        return [ca.DM(np.asarray(v, float).reshape(k, 1)) for v, k in zip(out, self.sizes)]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _Jacobian(name, self, opts)
        return self._jac

    def release(self):
        """Drop the Jacobian's callback (a reference cycle with this one) once the solve is over."""
        self._jac = None


class _Jacobian(ca.Callback):
    """Inputs: the design and the nominal outputs; outputs: d(output_i)/d(design), one block each."""

    def __init__(self, name, parent: ReducedFunction, opts):
        ca.Callback.__init__(self)
        self.parent = parent
        self.construct(name, opts)

    def get_n_in(self):
        return 1 + len(self.parent.sizes)

    def get_n_out(self):
        return len(self.parent.sizes)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.parent.n, 1) if i == 0 else ca.Sparsity.dense(self.parent.sizes[i - 1], 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.parent.sizes[i], self.parent.n)

    def eval(self, arg):
        blocks = self.parent.jacobians(np.asarray(arg[0], float).reshape(-1))
        return [ca.DM(np.asarray(b, float).reshape(k, self.parent.n)) for b, k in zip(blocks, self.parent.sizes)]



class IterationRecorder(ca.Callback):
    """IPOPT's ``iteration_callback``: calls ``record(x, f, g)`` at every iterate (CasADi's nlpsol outputs)."""

    def __init__(self, name: str, nx: int, ng: int, np_: int, record):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_, self.record = int(nx), int(ng), int(np_), record
        self.construct(name, {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        size = {"x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng, "p": self.np_, "lam_p": self.np_}
        return ca.Sparsity.dense(1, 1) if n == "f" else ca.Sparsity.dense(size.get(n, 0), 1)

    def eval(self, arg):
        d = dict(zip(ca.nlpsol_out(), arg))
        self.record(np.asarray(d["x"], float).reshape(-1), float(d["f"]), np.asarray(d["g"], float).reshape(-1))
        return [0]


__all__ = ["ReducedFunction", "IterationRecorder"]
