"""The event calendar: each body's next event time in a binary heap, O(log N) per change.

Three arrays hold it: `time[b]` the next event of body b [s], `heap[k]` the body at heap
slot k, `slot[b]` the heap slot of body b. The heap is ordered by (time, body): equal times
fall to the lower body id, so the order of events, and with it a run, is the same on every
machine and after every rebuild. A body's entry changes in place (its slot is known), so
changing one prediction costs O(log N) and no stale entries pile up.
"""

from ..jit import inlined, unit


@inlined
def _before(time, a, b):
    """Whether body a's event comes before body b's: earlier, or as early and a lower id."""
    return time[a] < time[b] or (time[a] == time[b] and a < b)


@inlined
def _swap(heap, slot, k, m):
    a = heap[k]
    b = heap[m]
    heap[k] = b
    heap[m] = a
    slot[b] = k
    slot[a] = m


@inlined
def _sift_up(time, heap, slot, k):
    while k > 0:
        parent = (k - 1) // 2
        if not _before(time, heap[k], heap[parent]):
            return
        _swap(heap, slot, k, parent)
        k = parent


@inlined
def _sift_down(time, heap, slot, k):
    n = heap.shape[0]
    while True:
        first = k
        left = 2 * k + 1
        if left < n and _before(time, heap[left], heap[first]):
            first = left
        if left + 1 < n and _before(time, heap[left + 1], heap[first]):
            first = left + 1
        if first == k:
            return
        _swap(heap, slot, k, first)
        k = first


@unit
def build_calendar(time, heap, slot):
    """Order every body of `time` into `heap` and `slot` (O(N)): a fresh run or a resume
    rebuilds the calendar from the predicted times alone."""
    n = time.shape[0]
    for b in range(n):
        heap[b] = b
        slot[b] = b
    for k in range(n // 2 - 1, -1, -1):
        _sift_down(time, heap, slot, k)


@unit
def reschedule(time, heap, slot, b, t):
    """Set body b's next event to t [s] and restore the order."""
    old = time[b]
    time[b] = t
    k = slot[b]
    if t < old:
        _sift_up(time, heap, slot, k)
    elif t > old:
        _sift_down(time, heap, slot, k)


@inlined
def next_event(time, heap):
    """(body, time [s]) of the calendar's first event."""
    b = heap[0]
    return b, time[b]


@inlined
def earliest(time):
    """(entry, time [s]) of the earliest entry of `time` by a scan, in the heap's order
    ((time, entry): ties go to the lower entry), for calendars small enough that a scan
    beats keeping a heap."""
    first = 0
    t_first = time[0]
    for p in range(1, time.shape[0]):
        if time[p] < t_first:
            first = p
            t_first = time[p]
    return first, t_first
