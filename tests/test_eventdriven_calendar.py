"""The event calendar against a plain sort: the first event after every change, ties to the
lower body, and the heap order held throughout."""

import numpy as np
from numba import njit

from snoflo.solver.eventdriven.calendar import build_calendar, next_event, reschedule


@njit
def _build(time, heap, slot):
    build_calendar(time, heap, slot)


@njit
def _reschedule_and_peek(time, heap, slot, b, t):
    reschedule(time, heap, slot, b, t)
    return next_event(time, heap)


def _ordered(time, heap, slot):
    for k in range(1, len(heap)):
        p = (k - 1) // 2
        assert (time[heap[p]], heap[p]) <= (time[heap[k]], heap[k])
    assert np.array_equal(heap[slot], np.arange(len(heap)))


def test_calendar_gives_the_first_event_after_every_change():
    rng = np.random.default_rng(5)
    for n in (1, 2, 9, 100):
        # few distinct times, so that ties are common
        time = rng.choice([0.5, 1.0, 1.5, np.inf], n).astype(float)
        heap = np.zeros(n, dtype=np.int64)
        slot = np.zeros(n, dtype=np.int64)
        _build(time, heap, slot)
        _ordered(time, heap, slot)
        for _ in range(3000):
            b = int(rng.integers(n))
            t = float(rng.choice([0.25, 0.5, 1.0, 2.0, np.inf]))
            first, t_first = _reschedule_and_peek(time, heap, slot, b, t)
            expected = min(range(n), key=lambda k: (time[k], k))
            assert (first, t_first) == (expected, time[expected])
            _ordered(time, heap, slot)
