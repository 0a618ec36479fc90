"""The project's errors: one base class, named subclasses (no heavy imports: every command raises them).

The command line maps them to exit codes in one place (:data:`samara_nlp.interface.common.EXIT_CODES`):
bad input is 2, a result that did not converge or is incomplete is 3.
"""
from __future__ import annotations

from ..numerics.errors import NoEquilibriumError, NotConvergedError, SamaraError


class CaseError(SamaraError, ValueError):
    """Bad input: one line naming the file, the key and what was expected."""

    def __init__(self, where: str, key: str | None, expected: str):
        self.where, self.key, self.expected = where, key, expected
        super().__init__(f"{where}: {key}: {expected}" if key else f"{where}: {expected}")


__all__ = ["SamaraError", "CaseError", "NotConvergedError", "NoEquilibriumError"]
