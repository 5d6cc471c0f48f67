"""Compilation of the model's inner loops (numba), with its machine code cached on disk.

The residual, the Jacobian, its factorisation and the Newton loop of the implicit step, the
wind at the tether nodes and the hull's equations are written once, as plain scalar Python loops in
their own modules (:mod:`tether_sim.cable`, :mod:`tether_sim.hull`, :mod:`tether_sim.wind`,
:mod:`tether_sim.step`, ...), and decorated with :func:`compiled`. numba turns them into machine code
the first time they run and keeps that code in ``__pycache__`` beside the sources (or in
``NUMBA_CACHE_DIR``), so later processes load it instead of compiling again.

A process that has to compile (a cold cache: the first run on a machine, or after the sources
changed) says so once on stderr, since it then sits silent for about a minute
(:data:`COMPILING_NOTICE`); a process that loads the cached code prints nothing.

Switching the JIT off, for debugging with pdb or coverage: ``TETHER_SIM_JIT=0`` (or numba's own
``NUMBA_DISABLE_JIT=1``). The same functions then run as the plain Python they are written in:
identical equations, much slower (a coupled step takes milliseconds instead of microseconds).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

JIT_ENABLED = os.environ.get("TETHER_SIM_JIT", "1").strip().lower() not in ("0", "false", "no", "off")
"""False when ``TETHER_SIM_JIT=0``: every :func:`compiled` function is left as plain Python."""

FAST_MATH = {"nsz", "arcp", "contract", "reassoc"}
"""LLVM's fast-math flags the compiled code may use: reassociation and contraction (FMA), which change
results at round-off level only. Not 'nnan'/'ninf': the Newton loop's finiteness checks must stay."""

COMPILING_NOTICE = ("tether_sim: compiling the model's step (first run with this cache, about a minute; "
                    "later runs load it)...")
"""The one line on stderr of a process whose compiled functions are not in the cache."""

if JIT_ENABLED:
    import numba
    from numba.core import event

    class _CompileNotice(event.Listener):
        """Prints :data:`COMPILING_NOTICE` at the first compilation of one of this package's functions.

        numba raises its ``numba:compile`` event only on a cache miss (a cached function is loaded
        without it), so a warm process stays quiet.
        """

        announced = False

        def on_start(self, event_: event.Event) -> None:
            if self.announced:
                return
            dispatcher = (event_.data or {}).get("dispatcher")
            module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
            if module.split(".")[0] == "tether_sim":
                self.announced = True
                print(COMPILING_NOTICE, file=sys.stderr, flush=True)

        def on_end(self, event_: event.Event) -> None:
            del event_

    event.register("numba:compile", _CompileNotice())

    def compiled(function: F) -> F:
        """Compile ``function`` in nopython mode, caching the machine code on disk.

        ``error_model='numpy'``: a division by zero gives inf/NaN as numpy does (the Newton loop
        checks for non-finite values and fails cleanly) instead of raising inside compiled code.
        """
        return numba.njit(cache=True, error_model="numpy", nogil=True, fastmath=FAST_MATH)(function)  # type: ignore[return-value]

    def inlined(function: F) -> F:
        """:func:`compiled`, and inlined into the compiled functions that call it (numba's ``inline='always'``).

        For a small helper called in an inner loop with array arguments: a call between compiled
        functions costs the arrays' reference counting (atomic operations, tens of nanoseconds), more
        than such a helper's arithmetic.
        """
        return numba.njit(cache=True, error_model="numpy", nogil=True, fastmath=FAST_MATH, inline="always")(function)  # type: ignore[return-value]

else:

    def compiled(function: F) -> F:
        """JIT off (``TETHER_SIM_JIT=0``): return ``function`` unchanged."""
        return function

    def inlined(function: F) -> F:
        """JIT off (``TETHER_SIM_JIT=0``): return ``function`` unchanged."""
        return function


__all__ = ["COMPILING_NOTICE", "JIT_ENABLED", "compiled", "inlined"]
