"""A graph's Newton Functions compiled to C, cached on disk by structure.

CasADi's virtual machine evaluates the decelerator's 10 x 5 Jacobian
(140,000 instructions) in about 1.1 ms; the same Function generated as C
(``casadi.CodeGenerator``) and compiled with ``cc -O1`` in about 0.14 ms, but
the compile takes about 20 s. So compiling is never automatic: ``samara
compile CASE`` does it once per model structure, and afterwards every
process that builds a graph of that structure loads the library instead of
building its Jacobian graph.

The key is the SHA-256 of the residual Function's generated C (the whole
graph: every operation and constant, parameters symbolic) with the CasADi
version and the compiler flags, so a changed model, mesh or option is
a different key and a stale library is never used. A library is installed
only after its values matched the virtual machine's at the case's start
point, and by an atomic rename, so a crash or a concurrent compile never
leaves half a file. ``SAMARA_NLP_CACHE`` names the folder (default
``$XDG_CACHE_HOME/samara_nlp``, else ``~/.cache/samara_nlp``); ``off``
disables the cache.
"""
from __future__ import annotations

from .errors import NotConvergedError

import hashlib
import logging
import os
import time
from pathlib import Path

import casadi as ca
import numpy as np

from .interrupt import check as check_stop

log = logging.getLogger(__name__)

FLAGS = ("-O1", "-shared", "-fPIC")
FUNCTIONS = ("newton_data", "residual_dense")    # what a Newton iteration and its line search evaluate
# above this many instructions the C file is tens of MB and cc takes many minutes (20 s at 140,000)
MAX_INSTRUCTIONS = 600_000
# a graph of kernels mapped over a mesh (an MX Function, core/assembly.py) generates each kernel once and its
# index maps as data: its residual's C, measured on the decelerator, is 0.13 MB at 10 x 5, 0.86 at 40 x 20,
# 3.2 at 80 x 40 (residual and Jacobian 27 MB, cc -O1 43 s) and 13.8 MB at 160 x 80 (110 MB)
MAX_MX_SOURCE = 4_000_000
CHECK_RTOL = 1e-12


class CompileError(NotConvergedError):
    """Compiling was not possible (no compiler, too large, or the compiled values differ)."""


def cache_dir() -> Path | None:
    """The folder of compiled libraries, or None when ``SAMARA_NLP_CACHE=off``."""
    env = os.environ.get("SAMARA_NLP_CACHE", "").strip()
    if env.lower() == "off":
        return None
    if env:
        return Path(env).expanduser() / "compiled"
    from . import xdg_home

    return xdg_home() / "samara_nlp" / "compiled"      # a relative XDG_CACHE_HOME is ignored (XDG spec)


def _source(residual: ca.Function) -> str:
    """The residual's generated C: every operation and constant, deterministic (its serialisation is
    not: it changes once a Jacobian has been formed from the same expressions, measured)."""
    gen = ca.CodeGenerator("key")
    gen.add(residual)
    return gen.dump()


def structure_key(residual: ca.Function, source: str | None = None) -> str:
    """``source``: the residual's C if already generated (0.36 s at the decelerator's 80 x 40)."""
    h = hashlib.sha256()
    h.update(f"casadi {ca.__version__}; {' '.join(FLAGS)}; {','.join(FUNCTIONS)}\n".encode())
    h.update((_source(residual) if source is None else source).encode())
    return h.hexdigest()[:32]


def _size_prefix(residual: ca.Function) -> str:
    return f"samara_{residual.nnz_in(0)}_{residual.nnz_in(1)}_"


def library_name(residual: ca.Function, source: str | None = None) -> str:
    """The compiled library's file name: the unknowns' and parameters' counts, then the structure key
    (so a lookup hashes the graph only where a library of that size exists: 0.3 s at 80 x 40)."""
    return f"{_size_prefix(residual)}{structure_key(residual, source)}.so"


def lookup(residual: ca.Function) -> dict | None:
    """The compiled Functions for this residual's structure, if ``samara compile`` made them."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        if not any(folder.glob(_size_prefix(residual) + "*.so")):    # none of this size: no key to compute
            return None
    except OSError:
        return None
    source = _source(residual) if residual.is_a("MXFunction") else None    # generated once for both
    if too_large(residual, source):
        return None
    path = folder / library_name(residual, source)
    if not path.is_file():
        return None
    why = _unverified(path)
    if why:     # a truncated library crashed every command (SIGBUS at dlopen), a foreign one solved another model
        # without a seal: a library of a version before seals (info: every command would warn), else a warning
        (log.info if why.startswith("no readable seal") else log.warning)(
            "ignoring the compiled library %s: %s (samara compile makes it again)", path, why)
        return None
    try:
        return {name: ca.external(name, str(path)) for name in FUNCTIONS}
    except RuntimeError as exc:           # a damaged or foreign file: ignored, the VM is used
        log.warning("ignoring the compiled library %s: %s", path, str(exc).splitlines()[0])
        return None


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _seal_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _unverified(path: Path) -> str | None:
    """Why the library at ``path`` is not the one ``samara compile`` checked and installed there (None: it
    is): its seal, written at install, holds the library's name and SHA-256."""
    try:
        seal = _seal_path(path).read_text(encoding="utf-8").split()
        digest = _digest(path)
    except (OSError, UnicodeDecodeError):
        return "no readable seal beside it"
    if seal != [path.name, digest]:
        return "its content is not the library installed under its name (damaged or replaced)"
    return None


def too_large(residual: ca.Function, source: str | None = None) -> str | None:
    """Why this residual's Newton Functions are too large to compile (None: they are not). Their
    Jacobian is 14-15 residual evaluations (measured on the decelerator's flat SX graph at every mesh);
    a graph of mapped kernels is judged by the size of its residual's C."""
    if residual.is_a("MXFunction"):
        size = len(_source(residual) if source is None else source)
        if size > MAX_MX_SOURCE:
            return (f"its residual's C is {size} bytes, above {MAX_MX_SOURCE}: with its Jacobian about "
                    f"{8 * size // 1_000_000} MB of C, cc would take too long (a coarser mesh compiles; this one "
                    "stays on CasADi's virtual machine)")
        return None
    n = residual.n_instructions()
    if n * 15 > MAX_INSTRUCTIONS:
        return (f"its residual has {n} instructions, so residual and Jacobian about {15 * n}: above "
                f"{MAX_INSTRUCTIONS}, cc would take too long (a coarser mesh compiles; this one stays on "
                "CasADi's virtual machine)")
    return None


def compiler() -> str:
    import shutil

    cc = os.environ.get("CC", "").strip() or "cc"
    found = shutil.which(cc)
    if found is None:
        raise CompileError(f"no C compiler '{cc}' on PATH (set CC to one)")
    return found


def compile_functions(residual: ca.Function, build, x, p) -> tuple[Path, dict]:
    """Generate, compile, check and install the Functions ``build()`` returns (name -> VM Function, the
    names of :data:`FUNCTIONS`) under ``residual``'s key. ``build`` is called only once the cache, the size
    and the compiler allow compiling (forming the Jacobian is the expensive part). Returns the library's
    path and timings (with one ``newton_data`` evaluation at (x, p) on the virtual machine and compiled, ms)."""
    import subprocess
    import tempfile

    folder = cache_dir()
    if folder is None:
        raise CompileError("the cache is off (SAMARA_NLP_CACHE=off)")
    why = too_large(residual)
    if why:
        raise CompileError(why)
    cc = compiler()
    functions = build()
    size = sum(f.n_instructions() for f in functions.values())
    key = structure_key(residual)
    folder.mkdir(parents=True, exist_ok=True)
    timings = {"instructions": size}
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        t0 = time.perf_counter()
        gen = ca.CodeGenerator(f"samara_{key}.c", {"with_header": False})
        for name in FUNCTIONS:
            gen.add(functions[name])
        src = gen.generate(tmp + os.sep)
        timings["generate_s"] = time.perf_counter() - t0
        lib = Path(tmp) / f"{_size_prefix(residual)}{key}.so"
        t0 = time.perf_counter()
        run = subprocess.run([cc, *FLAGS, src, "-o", str(lib)], capture_output=True, text=True)
        timings["compile_s"] = time.perf_counter() - t0
        check_stop()        # a Ctrl-C stopped cc too: an interrupt, not a compiler failure; nothing installed
        if run.returncode < 0:
            raise CompileError(f"{cc} was stopped by signal {-run.returncode}")
        if run.returncode != 0:
            text = (run.stderr or run.stdout or "").strip()
            if "No space left on device" in text:     # a full cache disk: a write error, as every command's
                import errno

                raise OSError(errno.ENOSPC, "No space left on device", str(folder))
            lines = text.splitlines()
            # the compiler's own diagnosis, not the caret line under it ("|   ^~~~~~" was the message)
            said = [ln for ln in lines if "error" in ln.lower()] or lines
            raise CompileError(f"{cc} failed: {said[-1].strip()[:200] if said else f'exit {run.returncode}'}")
        for name in FUNCTIONS:
            _check(name, functions[name], ca.external(name, str(lib)), x, p)
        target = folder / lib.name
        seal = Path(tmp) / (lib.name + ".sha256")
        seal.write_text(f"{target.name} {_digest(lib)}\n", encoding="utf-8")
        os.replace(lib, target)
        os.replace(seal, _seal_path(target))     # after the library: a library without its seal is not used
    timings["vm_ms"] = _evaluation_ms(functions["newton_data"], x, p)
    timings["compiled_ms"] = _evaluation_ms(ca.external("newton_data", str(target)), x, p)
    return target, timings


def _evaluation_ms(fun, x, p, repeats=50):
    from .bridge import FastFunction

    ff = FastFunction(fun)
    ff(x, p)
    t0 = time.perf_counter()
    for _ in range(repeats):
        ff(x, p)
    return (time.perf_counter() - t0) / repeats * 1e3


def _check(name, vm, compiled, x, p):
    a = [np.asarray(v.nonzeros(), float) for v in vm.call([ca.DM(x), ca.DM(p)])]
    b = [np.asarray(v.nonzeros(), float) for v in compiled.call([ca.DM(x), ca.DM(p)])]
    for u, v in zip(a, b):
        scale = max(float(np.max(np.abs(u))) if u.size else 0.0, 1e-300)
        if u.shape != v.shape or float(np.max(np.abs(u - v), initial=0.0)) > CHECK_RTOL * scale:
            raise CompileError(f"the compiled {name} differs from CasADi's at the start point")


__all__ = ["cache_dir", "structure_key", "library_name", "lookup", "too_large", "compiler", "compile_functions", "CompileError",
           "FUNCTIONS"]
