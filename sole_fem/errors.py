"""softsole's errors: one base class, bad input, and solver / internal failures.

Standard library only, so that every package (``sole_fem``, ``walking_control``,
``cosim``) can raise them. Raise them where the cause is known; the ``softsole``
command line (``cosim.cli``) maps them once to its exit status:

- :class:`InputError` (also a ``ValueError``, so ``except ValueError`` keeps working):
  the caller gave something that is not allowed — exit status 2. The message names
  the field and says what is allowed.
- :class:`SolverError` (also a ``RuntimeError``): a computation on valid input did
  not succeed (a Newton solve that does not converge, a simulator that stops) —
  exit status 3. The message says what failed and, where known, what to try.
- :class:`SoftsoleError`: their common base.

A plain ``ValueError`` raised by existing validation code counts as bad input too.
"""

from __future__ import annotations

__all__ = ["SoftsoleError", "InputError", "SolverError"]


class SoftsoleError(Exception):
    """Base class of every error softsole raises on purpose."""


class InputError(SoftsoleError, ValueError):
    """Bad input: a value, file or option that is not allowed (exit status 2)."""


class SolverError(SoftsoleError, RuntimeError):
    """A solver or internal failure on valid input (exit status 3)."""
