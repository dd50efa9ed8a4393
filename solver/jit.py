"""One place for the Numba flags of every compiled kernel.

`cache=True` keeps start-up warm; `fastmath` stays off because it lets LLVM reorder
floating-point sums, which would break bit-identical reruns and resumes. Small helpers on
the per-step path are inlined at Numba-IR level: a real call would pay reference counting
on every array argument, which costs more than the arithmetic of a nine-disk scene.
"""
from numba import njit

# `_nrt=False` compiles without the reference-counting runtime: the kernels only index
# arrays they are given (temporaries come from solver.workspace), and skipping the atomic
# reference counts on every array argument halves the cost of a step of a small scene.
JIT_OPTIONS = {"cache": True, "fastmath": False, "nogil": True, "_nrt": False}


def kernel(fn):
    """Compile `fn` with the project's Numba options (a callable entry point)."""
    return njit(**JIT_OPTIONS)(fn)


def inlined(fn):
    """Compile `fn` for inlining into its compiled callers."""
    return njit(inline="always", **JIT_OPTIONS)(fn)
