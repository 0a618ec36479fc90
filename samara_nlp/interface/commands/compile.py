"""``samara compile``: compile a case's Newton Functions to C, once per model structure.

Afterwards every ``samara`` process that builds a graph of the same
structure (same model, options and mesh; any parameter values) evaluates
the residual and its exact Jacobian through the compiled library instead of
CasADi's virtual machine, and does not build the Jacobian graph at all (see
:mod:`samara_nlp.numerics.compiled`). The library is checked against the
virtual machine before it is installed.

Exit codes: 0 compiled (or already compiled), 2 bad input, no compiler, too
large to compile, or the compiled values differ.
"""
from __future__ import annotations

import sys

from ...core.errors import CaseError
from ..common import add_case_arguments, plain_text

EXIT_OK = 0


def register(sub):
    p = sub.add_parser("compile", help="compile a case's residual and Jacobian to C for its structure (cached)",
                       description=plain_text(" ".join(__doc__.split("\n\n")[:2])))
    add_case_arguments(p)
    p.set_defaults(func=cmd_compile)


def _check_cache(folder):
    """The cache folder can be made and written, before the graph is built (SAMARA_NLP_CACHE=/dev/null or a
    file was a NotADirectoryError traceback after the build, /sys a PermissionError)."""
    import os
    import tempfile

    if folder is None:
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        # named by what chose the folder: SAMARA_NLP_CACHE, else the default under XDG_CACHE_HOME or HOME
        where = next((v for v in ("SAMARA_NLP_CACHE", "XDG_CACHE_HOME") if os.environ.get(v, "").strip() and
                      (v == "SAMARA_NLP_CACHE" or os.path.isabs(os.environ[v].strip()))),
                     "HOME (the default cache folder ~/.cache/samara_nlp)")
        raise CaseError(where, str(folder), f"a folder the compiled libraries can be written to "
                        f"({exc.strerror or exc}; SAMARA_NLP_CACHE names another, off turns the cache off)") from None


def cmd_compile(args):
    import numpy as np

    from ... import build
    from ...numerics.compiled import CompileError, cache_dir, lookup, structure_key
    from ..common import load_from_args as _load

    case = _load(args)
    _check_cache(cache_dir())
    system = build(case)
    g = system.graph
    x, p = np.asarray(system.x0, float), np.asarray(system.p0, float)
    head = f"{case.model}: {case.name}  ({case.title})\nstructure {structure_key(g.residual)}: {system.nx} unknowns"
    if lookup(g.residual) is not None:
        print(head)
        print(f"already compiled: {cache_dir()}")
        return EXIT_OK
    if sys.stderr.isatty():
        print(f"compiling {system.nx} unknowns' residual and Jacobian with cc -O1 (about 20 s at the "
              "decelerator's 10 x 5, 2.5 min at 20 x 10) ...", file=sys.stderr, flush=True)
    try:
        path, t = g.compile(x, p)
    except CompileError as exc:
        raise CaseError(str(args.case), None, f"cannot be compiled: {exc}") from None
    vm_ms, c_ms = t["vm_ms"], t["compiled_ms"]
    print(head)
    print(f"{t['instructions']} instructions; C generated in {t['generate_s']:.1f} s, compiled in "
          f"{t['compile_s']:.1f} s; checked against CasADi's virtual machine at the start point")
    print(f"residual and Jacobian: {vm_ms:.3f} ms on the virtual machine, {c_ms:.3f} ms compiled "
          f"({vm_ms / c_ms:.1f} x)")
    print(f"written {path}")
    return EXIT_OK
