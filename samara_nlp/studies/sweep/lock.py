"""The output lock of a sweep: :class:`samara_nlp.core.lock.OutputLock` (in core since every command
that writes a file takes it before its start-up, without importing the sweep)."""
from ...core.lock import OutputLock  # noqa: F401
