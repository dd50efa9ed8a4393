"""The typed records the kernels share: NumPy structured dtypes with named fields.

A record that changes in the time loop (the top block, the clock, the counters, the interval
sums) is a one-element structured array, so a kernel updates it in place by name:
``top = state.top[0]; top.y += dy``. Per-pair and per-bin records are arrays of them. The
float records keep the slot order of the plain vectors that checkpoints of format 1 stored,
so those read back as views (see `storage.migrate.state_of_any_format`).
"""

import numpy as np

f8 = np.float64
i8 = np.int64

#: the top block
TOP = np.dtype(
    [
        ("x", f8),  # horizontal shift of the top row, wrapped into [0, L) [m]
        ("y", f8),  # height of the top row's centres [m]
        ("vy", f8),  # vertical speed [m/s]
        ("ay", f8),  # vertical acceleration at the last force evaluation [m/s^2]
        ("fx", f8),  # x force of the free disks on the block at the last evaluation [N]
        ("fy", f8),  # y force of the free disks on the block at the last evaluation [N]
        ("drift", f8),  # horizontal distance moved since the neighbour list was built [m]
        ("y_ref", f8),  # height when the neighbour list was built [m] (NaN: build it)
    ]
)

#: the clock
CLOCK = np.dtype(
    [
        ("t", f8),  # simulated time [s]
        ("profile_t", f8),  # time of the last profile sample [s]
    ]
)

#: counters since t = 0 and the live length of the pair list
COUNTERS = np.dtype(
    [
        ("steps", i8),  # fixed steps taken
        ("jumps", i8),  # free-flight jumps taken
        ("overlaps", i8),  # overlapping pairs at the last force evaluation
        ("rebuilds", i8),  # neighbour-list rebuilds
        ("n_pairs", i8),  # live length of the pair list
    ]
)

#: contact history of one listed pair
HIST = np.dtype(
    [
        ("dmax", f8),  # largest overlap of the current contact [m]
        ("d0", f8),  # plastic offset delta_0 [m]
        ("s1", f8),  # separation at the previous evaluation [m] (inf = apart)
        ("s2", f8),  # separation two evaluations back [m]
        ("f", f8),  # force at the previous evaluation [N]
    ]
)

#: sums over the current averaging interval
SUMS = np.dtype(
    [
        ("time", f8),  # time covered [s]
        ("contact", f8),  # time with >= 1 active contact [s]
        ("multi", f8),  # time with a multi-particle contact [s]
        ("fx", f8),  # sum F_x dt on the top block [N s]
        ("fy", f8),  # sum F_y dt [N s]
        ("fx_multi", f8),  # sum F_x dt while a multi-particle contact is in progress [N s]
        ("fy_multi", f8),  # sum F_y dt, same [N s]
        ("y_top", f8),  # integral of y_top dt [m s]
        ("work_in", f8),  # work done on the free disks by the walls (and gravity) [J]
        ("dissipated", f8),  # energy dissipated in contacts [J]
        ("max_overlap", f8),  # largest overlap seen [m]
        ("steps", f8),  # fixed steps taken (exact in float64 to 2^53)
        ("jumps", f8),  # free-flight jumps taken
        ("profile_t", f8),  # total weight of the profile samples [s]
        ("multi_overlap", f8),  # time with some disk overlapping two or more others [s]
        ("collisions", f8),  # collisions (event-driven), contact onsets (soft) [-]
        ("forced_elastic", f8),  # collisions the collapse guard made elastic [-]
        ("event_time", f8),  # time covered by the event-driven method [s]
    ]
)

#: the event-driven method's collapse guard: its window of collisions, and totals since t = 0
GUARD = np.dtype(
    [
        ("window_t", f8),  # start of the current window [s]
        ("window_n", i8),  # collisions in it
        ("window_elastic", i8),  # forced-elastic collisions in it
        ("collisions", i8),  # collisions since t = 0
        ("forced_elastic", i8),  # forced-elastic collisions since t = 0
    ]
)

#: y-profile sums of one bin over the interval, weighted by sample time
PROFILE = np.dtype(
    [
        ("count", f8),  # disk count x dt [s]
        ("vx", f8),  # sum vx dt [m]
        ("vy", f8),  # sum vy dt [m]
        ("vx2", f8),  # sum vx^2 dt [m^2/s]
        ("vy2", f8),  # sum vy^2 dt [m^2/s]
        ("area", f8),  # the disks' areas within the bin, cut by its edges, x dt [m^2 s]
    ]
)

#: rheology sums of one y bin over the interval, weighted by sample time (solver.rheology)
RHEO = np.dtype(
    [
        ("disks", f8),  # disk count x dt [s]
        ("mass", f8),  # sum m dt [kg s]
        ("mvx", f8),  # sum m vx dt [kg m]
        ("mvy", f8),  # sum m vy dt [kg m]
        ("mvxx", f8),  # sum m vx^2 dt [kg m^2/s]
        ("mvyy", f8),  # sum m vy^2 dt [kg m^2/s]
        ("mvxy", f8),  # sum m vx vy dt [kg m^2/s]
        ("spin", f8),  # sum omega dt [rad]
        ("cxx", f8),  # sum f_x l_x dt over contacts whose contact point is in the bin [N m s]
        ("cyy", f8),  # sum f_y l_y dt [N m s]
        ("cxy", f8),  # sum f_x l_y dt [N m s]
        ("cyx", f8),  # sum f_y l_x dt [N m s]
        ("contacts", f8),  # contacts x dt [s]
        ("sliding", f8),  # contacts at the Coulomb limit x dt [s]
        ("rattlers", f8),  # disks centred in the bin with fewer than two contacts x dt [s]
        ("held_bonds", f8),  # contacts of the other disks centred in the bin x dt [s]
    ]
)

#: what one force evaluation (or one part of it) reports
EVAL = np.dtype(
    [
        ("fx", f8),  # x force of the free disks on the top block [N]
        ("fy", f8),  # y force on the top block [N]
        ("active", i8),  # active contacts
        ("multi", i8),  # 1 if some disk has two or more active contacts
        ("overlaps", i8),  # pairs in overlap (force or not)
        ("dissipated", f8),  # energy dissipated in this evaluation [J]
        ("max_overlap", f8),  # largest overlap [m]
        ("max_pair", i8),  # list index of the pair with the largest overlap (-1: none)
        ("multi_overlap", i8),  # 1 if some disk overlaps two or more others (force or not)
        ("onsets", i8),  # pairs that came into overlap since the last evaluation
    ]
)

#: what one part's disk loop of a move reports
PART = np.dtype(
    [
        ("dy", f8),  # sum of the y displacements [m]
        ("stale", i8),  # 1 if some disk moved more than skin / 2 since the list was built
        ("bad", i8),  # first disk that is not finite or outside the cell, -1 if none
    ]
)

#: contacts of one body counted by one part of a force evaluation
COUNTS = np.dtype(
    [
        ("active", np.int8),  # active contacts
        ("overlap", np.int8),  # overlapping pairs, force or not
    ]
)

#: a list entry's force on a disk of a higher part, which that part adds after its own
SPILL = np.dtype(
    [
        ("j", np.int32),  # the disk
        ("fx", f8),  # the force on it [N]
        ("fy", f8),
        ("active", np.int8),  # 1 if the entry is an active contact
        ("overlap", np.int8),  # 1 if its disks overlap
    ]
)

#: where each part's spills are: the first slot and how many
SPAN = np.dtype([("first", i8), ("count", i8)])

#: where a kernel failed: the offending value, the disk (-1: none or the top block), the time
INFO = np.dtype([("value", f8), ("index", i8), ("time", f8)])

#: the time loop's own flags between two events of one kernel call
LOOP = np.dtype(
    [
        ("stale", np.bool_),  # the pair list must be rebuilt before the next evaluation
        ("jump_limit", f8),  # after a jump: the largest overlap the next evaluation may see [m]
    ]
)

#: a Verlet step whose list rebuild overflowed after its move, to be finished once the list
#: has grown: its start time and length [s], the block's forces before it [N], its
#: displacement [m] and the work of gravity in it [J]
PENDING = np.dtype(
    [
        ("pending", np.bool_),
        ("t", f8),
        ("h", f8),
        ("fx", f8),
        ("fy", f8),
        ("dx", f8),
        ("dy", f8),
        ("g_work", f8),
    ]
)


def record(dtype: np.dtype) -> np.ndarray:
    """A zeroed one-element array of `dtype` (a kernel updates its [0] in place)."""
    return np.zeros(1, dtype=dtype)
