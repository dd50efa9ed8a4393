"""One place for the Numba flags of every compiled kernel.

`cache=True` keeps start-up warm; `fastmath` stays off because it lets LLVM reorder
floating-point sums, which would break bit-identical reruns and resumes. Small helpers on
the per-step path are inlined at Numba-IR level: a real call would pay reference counting
on every array argument, which costs more than the arithmetic of a nine-disk scene.
"""

from typing import Any

import numba
from numba import njit

# `_nrt=False` compiles without the reference-counting runtime: the kernels only index
# arrays they are given (temporaries come from snoflo.solver.workspace), and skipping the atomic
# reference counts on every array argument halves the cost of a step of a small scene.
#
# `error_model="numpy"`: a float division by zero gives inf or NaN, which the run's checks
# name as a failure, instead of a Python exception raised from inside the kernel; it also
# drops the zero test before every division (the thesis scene's step 4 % faster, measured).
JIT_OPTIONS: dict[str, Any] = {
    "cache": True,
    "fastmath": False,
    "nogil": True,
    "_nrt": False,
    "error_model": "numpy",
}


def kernel(fn):
    """Compile `fn` with the project's Numba options (a callable entry point)."""
    return njit(**JIT_OPTIONS)(fn)


def inlined(fn):
    """Compile `fn` for inlining into its compiled callers."""
    return njit(inline="always", **JIT_OPTIONS)(fn)


#: only the explicit `prange` loops run on threads. Loop fusion stays off: it merged a
#: part loop with the next one, so that a part read disks another was still writing (a race
#: that changed results).
PARALLEL_OPTIONS: dict[str, Any] = {
    "prange": True,
    "fusion": False,
    "comprehension": False,
    "reduction": False,
    "inplace_binop": False,
    "setitem": False,
    "numpy": False,
    "stencil": False,
}


# A serial kernel loaded from the cache that calls a threaded one does not start Numba's
# thread pool (numba/numba#8578) and crashes on its first call; start it before any kernel.
numba.get_num_threads()


def threaded_kernel(fn):
    """Compile `fn` with its `prange` loops on Numba's threads (a real call, never inlined).

    Only large scenes call these; keeping them out of line keeps the inlined loop of a small
    scene as lean as a serial build.
    """
    options: dict[str, Any] = {"parallel": dict(PARALLEL_OPTIONS), **JIT_OPTIONS}
    return njit(**options)(fn)
