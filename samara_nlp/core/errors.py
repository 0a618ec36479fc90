"""The one error for bad input (no heavy imports: every command raises it)."""
from __future__ import annotations


class CaseError(ValueError):
    """Bad input: one line naming the file, the key and what was expected."""

    def __init__(self, where: str, key: str | None, expected: str):
        self.where, self.key, self.expected = where, key, expected
        super().__init__(f"{where}: {key}: {expected}" if key else f"{where}: {expected}")
