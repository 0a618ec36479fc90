"""The base of every error the engine raises on purpose (the lowest layer, so every layer can use it).
:mod:`samara_nlp.core.errors` adds bad input; the command line maps the classes to exit codes in one place
(:data:`samara_nlp.interface.common.EXIT_CODES`)."""
from __future__ import annotations


class SamaraError(Exception):
    """Every error the engine raises on purpose."""


class NotConvergedError(SamaraError, RuntimeError):
    """A computation did not reach an answer (a solve, a path, an integration, a compile step)."""


class NoEquilibriumError(NotConvergedError):
    """No equilibrium where one was needed to start from (a continuation's start, a held problem)."""


__all__ = ["SamaraError", "NotConvergedError", "NoEquilibriumError"]
