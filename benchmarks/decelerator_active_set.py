"""Active-set start for the decelerator's tension-only cords, counted (issue 30, fifth pass).

Each cord's taut/slack state is an input of the graph (a 0/1 vector; the graph is built once):
with the states held, a taut cord is a linear spring k (L - L0) and a slack one keeps the case's
residual stiffness, so the residual is smooth. From the interpolated coarse root: Newton with the
states held, the states reset from the new strains (taut where L > L0), repeated until no state
changes (capped, cycling stopped); then the model's own residual at the case's switch width by the
engine's Newton (full tolerance, fresh Jacobians). Prints the sparse LUs of every phase.
Measured result (docs/benchmarks.md, fifth pass): the loop does not settle from the refined start's
points; ``--basin`` shows why: the held-state system itself converges only near the root.

    python benchmarks/decelerator_active_set.py --coarse 40x20 --fine 80x40 [--pre none|wide-inner|wide-io]
        [--states coarse|start] [--how newton|io|inner+newton|inner+io] [--basin]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import samara_nlp
from samara_nlp.models.decelerator import components as C
from samara_nlp.models.decelerator import start as S
from samara_nlp.numerics import linalg
import importlib
SS = importlib.import_module("samara_nlp.solve.start")

from decelerator_level import build, root, sparse


def _state_physics(st):
    def physics(pts, fr, d, P):
        s, c = P["wing.span"], P["wing.chord"]
        L0 = d[0] * s + d[1] * c
        k = P.Ef * (c * d[2] + P.hem * d[3] + (s / st.Nc) * d[4]) / L0
        dv = pts[1] - pts[0]
        L = ca.sqrt(ca.dot(dv, dv))
        e = L - L0
        a = d[5]                                     # 1 taut, 0 slack
        T = k * (a + (1 - a) * P["fabric.compressive_stiffness_ratio"]) * e
        f = T * dv / L
        return [f, -f]
    return physics


def _strain_physics(pts, fr, d, P):
    L0 = d[0] * P["wing.span"] + d[1] * P["wing.chord"]
    return [ca.norm_2(pts[1] - pts[0]) / L0 - 1]


def _mid_physics(pts, fr, d, P):
    return [ca.vertcat((pts[0] + pts[1]) / 2, d[0] > 0)]


def active_set_functions(fine):
    """(Function (x, p, a) -> (r, J), Function (x, p) -> cord strains, number of cords): the model's
    element groups with the cords' kernels replaced by the held-state ones."""
    st = fine.info["structure"]
    x = ca.MX.sym("x", st.nx)
    p = ca.MX.sym("p", len(st.p_names))
    groups = C.element_groups(st)
    cords = [g for g in groups if g.kernel.name().startswith("cord_")]
    n = sum(g.size for g in cords)
    a = ca.MX.sym("a", n)
    outs, out_rows, jacs, j_rows, j_cols, strains, mids = [], [], [], [], [], [], []
    off = 0
    from samara_nlp.core.assembly import assemble, kernel_jacobian
    r_rest, J_rest, _ = assemble(x, p, [g for g in groups if g not in cords], st.nx)   # the model's own
    for g in cords:
        u, d = g.gather(x, p)
        kern, dofs = g.kernel, np.asarray(g.dofs, int)
        if g.frame is not None:     # the model's cords between nodes work in body axes; these do not
            dofs = np.hstack([dofs, np.tile(st.rigid_dofs, (g.size, 1))])
            u = ca.reshape(x[[int(i) for i in dofs.ravel()]], dofs.shape[1], g.size)
        kinds = tuple(kern.name()[len("cord_"):].split("_"))
        kinds = tuple(k2 for part in kinds for k2 in ([part.rstrip("0123456789")] *
                      (int(part[len(part.rstrip("0123456789")):]) if part[-1].isdigit() else 1)))
        pk = C.PointKernel(st, "cordstate", kinds, 6, _state_physics(st), (True, True), body_axes=False)
        sk = C.PointKernel(st, "cordstrain", kinds, 5, _strain_physics, None)
        dd = ca.vertcat(d[0:5, :], a[off:off + g.size].T, d[5:, :])
        strains.append(ca.vec(sk.kernel.map(g.size)(u, d, p)))
        mk = C.PointKernel(st, "cordmid", kinds, 5, _mid_physics, None)
        mids.append(mk.kernel.map(g.size)(u, d, p))
        off += g.size
        kern, d = pk.kernel, dd
        outs.append(ca.vec(kern.map(g.size)(u, d, p)))
        out_rows.append(np.asarray(g.rows, int).ravel())
        jf, jr, jc = kernel_jacobian(kern)
        if len(jr):
            jacs.append(ca.vec(jf.map(g.size)(u, d, p)))
            j_rows.append(np.asarray(g.rows, int)[:, jr].ravel())
            j_cols.append(dofs[:, jc].ravel())
    nr = st.nx
    orow = np.concatenate(out_rows)
    Sm = ca.DM(ca.Sparsity.triplet(nr, orow.size, orow.tolist(), list(range(orow.size))), 1.0)
    r = ca.mtimes(Sm, ca.vertcat(*outs)) + r_rest
    rr, cc = np.concatenate(j_rows), np.concatenate(j_cols)
    key = cc.astype(np.int64) * nr + rr
    uniq, where = np.unique(key, return_inverse=True)
    A = ca.DM(ca.Sparsity.triplet(uniq.size, key.size, where.tolist(), list(range(key.size))), 1.0)
    sp = ca.Sparsity.triplet(nr, st.nx, (uniq % nr).tolist(), (uniq // nr).tolist())
    J = ca.MX(sp, ca.mtimes(A, ca.vertcat(*jacs))) + J_rest
    from samara_nlp.core import EquilibriumSystem
    from samara_nlp.models.decelerator.model import _scales_function
    xsc, rsc = _scales_function(st)(p)
    pa = ca.vertcat(p, a)
    held = EquilibriumSystem(fine.name + "_held_states", x, pa, r, jacobian=J, x_names=fine.x_names,
                             p_names=list(fine.p_names) + [f"cord_state[{i}]" for i in range(n)],
                             r_names=fine.r_names, x_scale=xsc, r_scale=rsc, x0=fine.x0,
                             p0=np.concatenate([fine.p0, np.ones(n)]), hints=fine.hints, info=fine.info)
    return held, ca.Function("cord_strains", [x, p], [ca.vertcat(*strains), ca.horzcat(*mids).T]), n


def coarse_states(coarse, xc, E_fine, x_fine, p_fine):
    """Each fine cord's state from the coarse root's nearest cord of the same direction (body axes,
    the cords' mid-points)."""
    from scipy.spatial import cKDTree
    _, Ec, _ = active_set_functions(coarse)
    ec, mc = (np.asarray(v) for v in Ec(xc, coarse.p0))
    _, mf = (np.asarray(v) for v in E_fine(x_fine, p_fine))
    state = np.zeros(mf.shape[0])
    for span in (0.0, 1.0):
        ic, jf = mc[:, 3] == span, mf[:, 3] == span
        _, nn = cKDTree(mc[ic, :3]).query(mf[jf, :3])
        state[jf] = (ec.ravel()[ic][nn] > 0).astype(float)
    return state


def held_solve(held, x, pa, tol, how):
    """The held-state system solved by the engine: inner problem, then inner/outer (or Newton)."""
    inner = held.hints.inner
    hold, release = list(inner.hold), list(inner.release)
    out = []
    if "inner" in how:
        sub = held.hold(hold, release)
        hi = [held.x_index(nm) for nm in hold]
        keep = [i for i in range(held.nx) if i not in hi]
        m0 = sparse()
        sol = SS.newton(sub, x[keep], np.concatenate([pa, x[hi]]), tol=tol, max_iter=30)
        out.append(("inner", sparse() - m0, bool(sol.converged)))
        if not sol.converged:
            return x, False, out
        x = x.copy()
        x[keep] = sol.x_vec
    m0 = sparse()
    if "io" in how:
        sol = SS.inner_outer(held, x, pa, hold=hold, release=release, tol=tol, max_outer=40)
    else:
        sol = SS.newton(held, x, pa, tol=tol, max_iter=30)
    out.append(("full", sparse() - m0, bool(sol.converged)))
    return (sol.x_vec if sol.converged else x), bool(sol.converged), out


def basin(coarse, xc, fine, cache):
    """Newton on the held-state system (the fine root's own states, or the coarse root's) against Newton on
    the model at the case's switch, from the refined start's points and from points between the 3e-5 root
    and the fine root (which is solved once and cached)."""
    _, xf = root(f"{fine.info['Nc']}x{fine.info['Ns']}", cache)
    x = S.interpolate_start(coarse, xc, fine)
    held, E, n = active_set_functions(fine)
    p = fine.p0
    e = np.asarray(E(xf, p)[0]).ravel()
    st = (e > 0).astype(float)
    print(f"strains at the fine root: {int((e > 0).sum())} > 0, {int((np.abs(e) < 1e-6).sum())} within 1e-6 of 0, "
          f"{int((np.abs(e) < 1e-7).sum())} within 1e-7, {int((e < -1e-6).sum())} < -1e-6")
    pa = np.concatenate([p, st])
    xs, rs = held.scales(pa)
    sol = SS.newton(held, xf, pa, tol=1e-9, max_iter=12)
    print(f"held-state Newton from the fine root itself, its own states: {sol.message[:110]}")
    k = fine.p_index("fabric.compressive_stiffness_ratio")
    cs = coarse_states(coarse, xc, E, x, p)
    print(f"cords {n}, taut at the fine root {int(st.sum())}, the coarse root's states agree on {int((cs == st).sum())}; "
          f"held-state residual at the fine root {np.max(np.abs(held.eval_residual(xf, pa) / rs)):.2g} (scaled)")
    starts = {"interpolated": x}
    m0 = sparse()
    starts["inner problem at 1e-4"], _ = SS.run_start(fine, p, S.REFINED_START[:1], x)
    n1 = sparse() - m0
    m0 = sparse()
    starts["full system at 3e-5"], _ = SS.run_start(fine, p, S.REFINED_START[:3], x)
    print(f"refined start steps: {n1} LUs to the first, {sparse() - m0} to the second")
    xw = starts["full system at 3e-5"]
    for t in (0.3, 0.1, 0.03, 0.01):
        starts[f"root + {t} x (3e-5 root - root)"] = xf + t * (xw - xf)
    for ratio in (1e-4, 1e-2):                 # the slack cords' softness changed alone
        pr = np.concatenate([p, st])
        pr[k] = ratio
        for t in (1.0, 0.1, 0.01):
            m0 = sparse()
            sol = SS.newton(held, xf + t * (xw - xf), pr, tol=1e-6, max_iter=30)
            print(f"held, root's states, slack stiffness {ratio:g}, t = {t}: "
                  f"{'converged' if sol.converged else 'FAILED'} {sparse() - m0} LUs")
    for name, x0 in starts.items():
        for lab, sys_, pp, tol in (("held, root's states", held, pa, 1e-6), ("held, coarse states", held,
                                   np.concatenate([p, cs]), 1e-6), ("model at 1e-7", fine, p, 1e-9)):
            m0 = sparse()
            sol = SS.newton(sys_, x0, pp, tol=tol, max_iter=30)
            r = np.max(np.abs(sys_.eval_residual(sol.x_vec, pp) / sys_.scales(pp)[1]))
            print(f"{name:34s} {lab:20s} {'converged' if sol.converged else 'FAILED':9s} {sparse() - m0:3d} LUs, "
                  f"scaled residual {r:.2g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coarse", default="40x20")
    ap.add_argument("--fine", default="80x40")
    ap.add_argument("--tol", type=float, default=1e-6, help="scaled residual of each held-state solve")
    ap.add_argument("--how", default="newton", help="first loop: inner+io, io, inner+newton, newton")
    ap.add_argument("--then", default="newton", help="later loops (from the previous loop's root)")
    ap.add_argument("--states", choices=["coarse", "start"], default="coarse",
                    help="first states: the coarse root's (nearest cord) or the interpolated start's strains")
    ap.add_argument("--pre", choices=["none", "wide-inner", "wide-io"], default="wide-io",
                    help="the model's refined start steps first: the inner problem at the 1e-4 switch (and the full "
                         "system at 3e-5)")
    ap.add_argument("--max-loops", type=int, default=12)
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "samara_nlp_bench"))
    ap.add_argument("--basin", action="store_true", help="instead: where Newton on the held-state system converges")
    a_ = ap.parse_args()
    coarse, xc = root(a_.coarse, a_.cache)
    fine = build(a_.fine)
    if a_.basin:
        basin(coarse, xc, fine, a_.cache)
        return
    x = S.interpolate_start(coarse, xc, fine)
    t0 = time.process_time()
    held, E, n = active_set_functions(fine)
    p = fine.p0
    t_build = time.process_time() - t0
    pre = {"none": 0, "wide-inner": 1, "wide-io": 3}[a_.pre]
    m0 = sparse()
    if pre:
        x, done = SS.run_start(fine, p, S.REFINED_START[:pre], x)
    n_pre = sparse() - m0
    if a_.states == "coarse":
        state = coarse_states(coarse, xc, E, x, p)
    else:
        state = (np.asarray(E(x, p)[0]).ravel() > 0).astype(float)
    seen, loops = {state.tobytes()}, []
    n0 = sparse()
    settled = False
    for i in range(a_.max_loops):
        m0 = sparse()
        x, ok, log = held_solve(held, x, np.concatenate([p, state]), a_.tol, a_.how if i == 0 else a_.then)
        new = (np.asarray(E(x, p)[0]).ravel() > 0).astype(float)
        changed = int(np.sum(new != state))
        loops.append({"start taut": int(state.sum()), "LUs": sparse() - m0, "converged": bool(ok), "steps": log,
                      "taut": int(new.sum()), "of": n, "changed": changed})
        if not ok:
            loops[-1]["stopped"] = "the held-state solve failed"
            break
        if changed == 0:
            settled = True
            break
        if new.tobytes() in seen:
            loops[-1]["stopped"] = "the states cycle"
            break
        seen.add(new.tobytes())
        state = new
    n_active = sparse() - n0
    m0 = sparse()
    sol = samara_nlp.solve(fine, x0=x, method="newton")
    n_final = sparse() - m0
    o = sol.outputs
    print(json.dumps({"pre LUs": n_pre, "loops": loops, "settled": settled, "active-set LUs": n_active, "final newton LUs (the model at the case's switch)": n_final,
                      "total": n_pre + n_active + n_final, "cpu s (after the build)": round(time.process_time() - t0 - t_build, 2),
                      "build s": round(t_build, 2), "converged": bool(sol.converged),
                      **({"spin Hz": round(o["spin_rate_hz"], 5), "sink ft/s": round(o["sink_rate_ft_s"], 3),
                          "cone deg": round(o["cone_angle_deg"], 4)} if sol.converged else {"message": sol.message})},
                     indent=1))


if __name__ == "__main__":
    main()
