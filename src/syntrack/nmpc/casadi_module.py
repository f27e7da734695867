"""CasADi, imported only where a cascade-nmpc run needs it, with the one-line refusal where
the optimal extra is missing."""

from __future__ import annotations

import importlib

from syntrack.errors import UserError

MISSING = ("controller kind cascade-nmpc needs the optimal extra: "
           "pip install 'syntrack[optimal]'")


def require_casadi():
    """The casadi module; UserError (exit 2) when it is not installed."""
    try:
        return importlib.import_module("casadi")
    except ImportError:
        raise UserError(MISSING) from None
