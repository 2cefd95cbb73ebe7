"""Compiled (numba) kernels for the per-step hot path, with their NumPy reference forms.

Every kernel has a NumPy reference form beside it (``*_numpy``) that the call site uses when
the kernels are off; the tests compare the two to 1e-12 relative on recorded states (they
are in fact bit-identical, see below).

Switch: the environment variable ``ANCHORWBC_KERNELS`` = ``numba`` (default) or ``numpy``
(the reference forms, e.g. to debug or compare), read once at import; :data:`ENABLED` says
which is in force.  Without numba installed the NumPy forms are used.

Why only element-wise kernels.  The closed loop amplifies rounding: perturbing the torques
by 1e-15 relative per step moves the walk summary's largest torque jump by 3e-9 relative
(measured), and the results must stay equal to 1e-9.  A kernel must therefore perform
exactly the floating-point operations of the NumPy form in the same order.  Copies, sign
changes, element-wise products and sums, comparisons, max/min and integer bookkeeping are
exact in any order; reductions are not, and numba's ``np.dot`` (scipy's OpenBLAS 0.3.30,
its own call path) differs from NumPy's (OpenBLAS 0.3.31) in the last bit on every product
we tried.  So products stay in NumPy/LAPACK and the kernels take the element-wise work
around them: writing QP blocks and checking KKT conditions.

Compilation is cached (``cache=True``: the machine code is stored in ``__pycache__`` next
to each kernel module and loaded by every later process, campaign workers included; see
docs/performance.md for the first-run JIT cost and the cached-load time, measured by
:func:`warmup`).
"""

from __future__ import annotations

import glob
import hashlib
import os
import time

MODE = os.environ.get("ANCHORWBC_KERNELS", "numba").strip().lower()
if MODE not in ("numba", "numpy"):
    raise ValueError(f"ANCHORWBC_KERNELS={MODE!r}: use 'numba' or 'numpy'")

try:  # numba is a core dependency; the reference forms keep working without it
    import numba as _numba
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False
else:
    HAVE_NUMBA = True

#: True when the compiled kernels are used on the hot path.
ENABLED = MODE == "numba" and HAVE_NUMBA


def _drop_stale_cache() -> None:
    """Numba's cache notices a change of a kernel's own file, not of a kernel it calls in
    another file (a cached caller would keep the old callee's code).  So the kernels' cache
    in ``__pycache__`` is keyed by a hash of all kernel sources together: when any of them
    changes, the whole cache of this package is dropped and rebuilt on first use."""
    here = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(here, "*.py"))):
        with open(path, "rb") as fh:
            digest.update(fh.read())
    cache = os.path.join(here, "__pycache__")
    stamp = os.path.join(cache, "anchorwbc-kernels.sha256")
    try:
        with open(stamp, encoding="ascii") as fh:
            if fh.read().strip() == digest.hexdigest():
                return
    except OSError:
        pass
    try:
        for path in glob.glob(os.path.join(cache, "*.nb[ic]")):
            os.remove(path)
        os.makedirs(cache, exist_ok=True)
        with open(stamp, "w", encoding="ascii") as fh:
            fh.write(digest.hexdigest() + "\n")
    except OSError:  # a read-only install: numba then caches elsewhere (NUMBA_CACHE_DIR)
        pass


if ENABLED:
    _drop_stale_cache()


def jit(fn):
    """``numba.njit(cache=True)`` (the identity without numba)."""
    if not HAVE_NUMBA:  # pragma: no cover
        return fn
    return _numba.njit(cache=True, nogil=True)(fn)


def unwrap_interrupt(exc: BaseException) -> BaseException:
    """The ``KeyboardInterrupt`` behind ``exc`` if there is one, else ``exc``: a cached
    kernel runs a little Python (numba unpickles the dtype of each array it returns), and a
    Ctrl-C arriving there comes out as a ``SystemError`` caused by the interrupt."""
    seen = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return seen
        seen = seen.__cause__ or seen.__context__
    return exc


def warmup() -> float:
    """Compile (or load from the cache) every kernel by calling it once on small data;
    returns the wall time [s].  In a fresh cache directory (``NUMBA_CACHE_DIR``) this is the
    first-run JIT cost, otherwise the cached-load time."""
    t0 = time.perf_counter()
    if HAVE_NUMBA:
        # compiled or loaded only when asked; the kernel modules import this package (jit)
        from anchorwbc.kernels import (  # noqa: PLC0415 - numba
            active_set,
            certificates,
            com_terms,
            contacts,
            cost,
            daqp_inputs,
            inekf,
            interface,
            model_terms,
            qp_rows,
            tasks,
        )

        certificates.warmup()
        contacts.warmup()
        com_terms.warmup()
        inekf.warmup()
        qp_rows.warmup()
        active_set.warmup()
        tasks.warmup()
        cost.warmup()
        model_terms.warmup()
        interface.warmup()
        daqp_inputs.warmup()
    return time.perf_counter() - t0
