"""Sub-commands of ``samara`` beyond solve/show/plot, one module each.

A module here defines ``register(subparsers)``, adding its parser(s) with
``set_defaults(func=handler)``; a handler takes the parsed arguments and
returns the exit code (0 success, 3 not converged / incomplete). Bad input
is raised as :class:`samara_nlp.case.CaseError` or
:class:`samara_nlp.cli.InputError`, which the CLI turns into one line on
stderr and exit code 2.
"""
import importlib
import os


def register_all(subparsers):
    # the folder's modules by name (pkgutil.iter_modules would import inspect: a tenth of `samara --help`)
    names = {f[:-3] for d in __path__ for f in os.listdir(d) if f.endswith(".py") and not f.startswith("_")}
    for mod in sorted(names):
        module = importlib.import_module(f"{__name__}.{mod}")
        if hasattr(module, "register"):
            module.register(subparsers)
