"""The sub-commands of ``samara``, one module each (a module may hold a few commands that share their
helpers: continue/spin/roots, track/kinematics/stats, sensitivity/uncertainty).

A module here defines ``register(subparsers)``, adding its parser(s) with
``set_defaults(func=handler)``; a handler takes the parsed arguments and
returns the exit code (0 success, 3 not converged / incomplete). Bad input
is raised as :class:`samara_nlp.core.errors.CaseError` or
:class:`samara_nlp.interface.common.InputError`, which the CLI turns into one line on
stderr and exit code 2. Shared helpers live in :mod:`samara_nlp.interface.common`.
"""
import importlib

# command -> the module that registers it (a new command adds one line here)
COMMANDS = {
    "solve": "solve", "show": "show", "plot": "plot", "validate": "validate",
    "continue": "continuation", "spin": "continuation", "roots": "continuation",
    "sweep": "sweep", "optimize": "optimize", "sensitivity": "sensitivity", "uncertainty": "sensitivity",
    "simulate": "simulate", "coefficients": "coefficients", "compile": "compile", "fit": "fit",
    "track": "drops", "kinematics": "drops", "stats": "drops",
}


def register(subparsers, command=None):
    """Register ``command``'s module only (a fast start), or every command when it is not one of them."""
    modules = [COMMANDS[command]] if command in COMMANDS else sorted(set(COMMANDS.values()), key=_order)
    for mod in modules:
        importlib.import_module(f"{__name__}.{mod}").register(subparsers)


def _order(mod):
    return list(COMMANDS.values()).index(mod)   # --help lists the commands in the table's order
