"""The decelerator's element kernels compiled to C against CasADi's virtual machine (issue 30, eleventh pass).

Builds test 6 at 80 x 40, takes the element groups the model assembles, and times one Function that gathers
every group's unknowns from x and calls each group's mapped (contribution, Jacobian) kernel: once with the
kernels on the virtual machine, once with each kernel generated as C (`casadi.CodeGenerator`, `cc -O2`) and
loaded as an external. The frames' resolution and the assembly's sparse sums are not in either; the bridge's
whole (r, J) is printed beside them. A measurement, not a feature: the engine does not compile kernels.

    python benchmarks/decelerator_kernels_compiled.py      (writes k*.c, k*.so in a temporary directory)
"""
import os
import tempfile
import time, numpy as np, casadi as ca, samara_nlp, subprocess
from pathlib import Path
CASE = Path(__file__).resolve().parents[1] / 'cases' / 'decelerator' / 'test6.yaml'
os.chdir(tempfile.mkdtemp(prefix='samara_kernels_'))
from samara_nlp.core import assembly
cap = []
orig = assembly.assemble
def spy(x, p, groups, n_rows):
    cap.append(list(groups)); return orig(x, p, groups, n_rows)
import samara_nlp.models.decelerator.model as M
M.assemble = spy
c = samara_nlp.load_case(CASE, overrides={"mesh.strips": 80, "mesh.chord_nodes": 40})
s = samara_nlp.build(c)
groups = cap[0]
X = ca.MX.sym("x", s.nx); Pm = ca.MX.sym("p", s.graph.np_)
def whole(kind):
    outs = []
    for i, g in enumerate(groups):
        jf, jr, jc = assembly.kernel_with_jacobian(g.kernel)
        if kind == "c":
            name = f"k{i}"
            cg = ca.CodeGenerator(name + ".c", {"with_header": False}); cg.add(jf); cg.generate()
            subprocess.run(["cc", "-O2", "-shared", "-fPIC", name + ".c", "-o", name + ".so"], check=True)
            jf = ca.external(jf.name(), "./" + name + ".so")
        u, d = g.gather(X, Pm)
        cc_, jn = jf.map(g.size)(u, d, Pm)
        outs += [ca.vec(cc_), ca.vec(jn)]
    return ca.Function("w", [X, Pm], [ca.vertcat(*outs)])
x0, p0 = s.x0, s.p0


def per_call(F, seconds=2.0):
    F(x0, p0)
    t, n = time.perf_counter(), 0
    while time.perf_counter() - t < seconds:
        F(x0, p0)
        n += 1
    return (time.perf_counter() - t) / n * 1e3


# alternated, so that a change of the machine's load falls on both
times = {"vm": [], "c": []}
funcs = {kind: whole(kind) for kind in ("vm", "c")}
for _ in range(3):
    for kind in ("vm", "c"):
        times[kind].append(per_call(funcs[kind]))
bridge = per_call(s.graph.fast_newton)
import resource
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
print("| the element kernels' (c, dc/du), 80 x 40, all groups | ms per call (three runs) | virtual machine / this |")
print("|---|---|---:|")
vm = min(times["vm"])
for kind, label in (("vm", "CasADi virtual machine (the engine today)"), ("c", "generated C, cc -O2, as externals")):
    print(f"| {label} | {', '.join(f'{v:.2f}' for v in times[kind])} | {vm / min(times[kind]):.1f} |")
print(f"\nthe bridge's whole (r, J) (kernels, frames, sums; virtual machine): {bridge:.2f} ms; peak RSS {peak:.0f} MB")
