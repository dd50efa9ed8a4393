"""Contact forces over a pair list, with what each evaluation tells the measurements.

The list is sorted by (i, partner) and forces are added in list order, so every disk receives
its contributions in ascending partner order whichever search built the list: an all-pairs
list and a cell-built list give bit-identical forces.

Large scenes split the free disks into `prm.parts` index ranges (fixed by the config, never by
the thread count). Each range evaluates the entries of its own disks, adding into `frc` for
disks of its range and into a list of spills for the disks above it; a disk's force is then
its range's sum plus the spills of the lower ranges, in range and list order. The ranges can
run on separate threads and the result is the same bit for bit on any number of threads.

An evaluation reports into a records.EVAL record (`ws.ev`, or `ws.parts[c]` for part c).
"""

import math

import numpy as np
from numba import prange

from .contact import damping_coefficient, linear_dashpot, pair_force, stored_energy
from .geometry import min_image, wall_position
from .grains import (
    add_torque,
    approach_speed,
    clear_torques,
    contact_distance,
    equal_sizes,
    gather_torque,
    grains_of,
    has,
    pair_law,
    pair_stiffnesses,
    radius_of,
    reduced_mass,
    spill_torque,
    tangential_energy,
    tangential_force,
)
from .jit import inlined, internal, kernel, switch, threaded_kernel, threads_only, unit


@inlined
def part_bounds(n, n_parts, c):
    """Index range [lo, hi) of part c when n items are split into n_parts."""
    if n_parts == 1:  # no integer divisions on the path of small scenes
        return 0, n
    return (c * n) // n_parts, ((c + 1) * n) // n_parts


@inlined
def _first_entry(pair_i, n_pairs, disk):
    """First list index whose disk is >= `disk` (the list is sorted by disk)."""
    lo = 0
    hi = n_pairs
    while lo < hi:
        mid = (lo + hi) // 2
        if pair_i[mid] < disk:
            lo = mid + 1
        else:
            hi = mid
    return lo


@inlined
def _clear_part(c, lo, hi, n_free, frc, counts, trq):
    """Zero the forces (and torques) of disks lo..hi-1 and part c's contact counts of them
    and the walls."""
    clear_torques(trq, lo, hi)
    for k in range(lo, hi):
        frc[k, 0] = 0.0
        frc[k, 1] = 0.0
        counts[c, k].active = 0
        counts[c, k].overlap = 0
    for k in range(n_free, counts.shape[1]):
        counts[c, k].active = 0
        counts[c, k].overlap = 0


@inlined
def _pair_ids(pair_i, pair_j, p):
    """The disk ids of list entry p, unsigned: Numba indexes an array with a signed integer
    through a test for a negative (from the end) index, with an unsigned one directly (the
    thesis scene's step 5 % faster, measured)."""
    return np.uint32(pair_i[p]), np.uint32(pair_j[p])


@inlined
def _hysteretic_force(s, h, prm, reach, k1, k2, grains, i, j, n_free, top, dx, dy):
    """A hysteretic law's force on the pair of history h at separation s [m]
    (solver.contact.pair_force, prm.law)."""
    return pair_force(s, h.dmax, h.d0, h.s1, h.s2, h.f, prm.law, reach, k1, k2, prm.plastic)


@inlined
def _dashpot_force(zeta, s, h, prm, reach, k1, k2, grains, i, j, n_free, top, dx, dy):
    """The linear dashpot's force of damping ratio zeta on the pair (i, j) of history h at
    separation s [m] and offset (dx, dy) [m] from i to j (solver.contact.linear_dashpot)."""
    v_n = eta = 0.0
    if s < reach:
        v_n = approach_speed(grains, i, j, n_free, prm, top, dx / s, dy / s)
        eta = damping_coefficient(zeta, reduced_mass(grains.radius, i, j, n_free, prm), k1)
    return linear_dashpot(s, h.s1, h.f, reach, k1, v_n, eta, grains.h)


#: a pair's normal force and history: the dashpot's where the scene has one (its damping
#: ratio, grains.zeta), compiled only for such scenes; a hysteretic law's where it is None
_normal_force = switch(_dashpot_force, _hysteretic_force)


@inlined
def _pair_contact(p, pos, top, pair_i, pair_j, hist, prm, n_free, grains):
    """Force of listed pair p on its partner and its history: normal along the line of
    centres, tangential with friction (`grains`: the run's Grains).

    Returns (touching: False when apart now and at the last evaluation, so that nothing
    changed; fx, fy [N]; separation s [m]; contact distance [m]; active; energy lost [J];
    tangential force F_t [N]).
    """
    i, j = _pair_ids(pair_i, pair_j, p)
    if j < n_free:
        xj = pos[j, 0]
        yj = pos[j, 1]
    else:
        xj, yj = wall_position(j - n_free, prm.n_wall, prm.d, prm.period, prm.x_floor, top.x, top.y)
    dy = yj - pos[i, 1]
    dx = min_image(xj - pos[i, 0], prm.period)
    r2 = dx * dx + dy * dy
    h = hist[p]
    reach = contact_distance(grains.radius, i, j, n_free, prm.d)
    if h.s1 >= reach and r2 >= reach * reach:
        return False, 0.0, 0.0, 0.0, reach, False, 0.0, 0.0
    k1, k2, kt = pair_stiffnesses(grains.radius, i, j, n_free, prm.d, reach, prm.k1, prm.k2,
                                  prm.k_t)  # fmt: skip
    s = math.sqrt(r2)
    force, active, lost, h.dmax, h.d0, h.s1, h.s2, h.f = _normal_force(
        grains.zeta, s, h, prm, reach, k1, k2, grains, i, j, n_free, top, dx, dy
    )
    scale = force / s  # zero force adds exact zeros
    fx, fy, ft, slid = tangential_force(grains, p, i, j, n_free, prm, top, kt, dx / s, dy / s,
                                        scale * dx, scale * dy, force)  # fmt: skip
    return True, fx, fy, s, reach, active, lost + slid, ft


@inlined
def _count(count, counted, overlapping):
    """Add one entry's contact to a body's records.COUNTS; returns its (multi,
    multi_overlap) flags."""
    count.active += counted
    count.overlap += overlapping
    return count.active >= 2, count.overlap >= 2


@inlined
def _spill(spill, j, fx, fy, counted, overlapping):
    """Note an entry's force on disk j of a higher part (that part adds it after its own)."""
    spill.j = j
    spill.fx = fx
    spill.fy = fy
    spill.active = counted
    spill.overlap = overlapping


@unit
def _evaluate_part(
    c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts, spills, spans, report,
    grains,
):  # fmt: skip
    """Entries of the disks of part c: forces (and torques), contact counts, spills, and its
    `report`; with one part that is the whole evaluation, in list order."""
    n_free = pos.shape[0]
    own_lo, own_hi = part_bounds(n_free, n_parts, c)
    _clear_part(c, own_lo, own_hi, n_free, frc, counts, grains.trq)
    first = 0 if c == 0 else _first_entry(pair_i, n_pairs, own_lo)
    last = n_pairs if c == n_parts - 1 else _first_entry(pair_i, n_pairs, own_hi)
    fx_top = fy_top = lost_in = max_ov = 0.0
    n_active = n_over = n_spill = multi = multi_ov = onsets = 0
    max_pair = -1
    for p in range(first, last):
        touching, fx, fy, s, reach, active, lost, ft = _pair_contact(
            p, pos, top, pair_i, pair_j, hist, prm, n_free, grains
        )
        if not touching:
            continue
        i, j = _pair_ids(pair_i, pair_j, p)
        lost_in += lost
        if reach - s > max_ov:
            max_ov = reach - s
            max_pair = p
        # counts and force sums without data-dependent branches where possible: on large
        # scenes a mispredicted branch per entry costs more than the arithmetic
        overlapping = 1 if s < reach else 0
        counted = 1 if active else 0
        onsets += 1 if overlapping and hist[p].s2 >= reach else 0  # apart at the last one
        n_over += overlapping
        n_active += counted
        frc[i, 0] -= fx
        frc[i, 1] -= fy
        add_torque(grains.trq, i, -radius_of(grains.radius, i, prm.d) * ft)
        m_a, m_o = _count(counts[c, i], counted, overlapping)
        if j < own_hi or j >= n_free:
            if j < n_free:
                frc[j, 0] += fx
                frc[j, 1] += fy
                add_torque(grains.trq, j, -radius_of(grains.radius, j, prm.d) * ft)
            elif j >= n_free + prm.n_wall:
                fx_top += fx
                fy_top += fy
            m_a2, m_o2 = _count(counts[c, j], counted, overlapping)
            m_a |= m_a2
            m_o |= m_o2
        else:
            _spill(spills[first + n_spill], j, fx, fy, counted, overlapping)
            torque = -radius_of(grains.radius, j, prm.d) * ft
            spill_torque(grains.spill_trq, first + n_spill, torque)
            n_spill += 1
        if m_a:
            multi = 1
        if m_o:
            multi_ov = 1
    spans[c].first = first
    spans[c].count = n_spill
    _report(report, fx_top, fy_top, n_active, multi, n_over, lost_in, max_ov, max_pair, multi_ov,
            onsets)  # fmt: skip


@internal
def _evaluate_part_call(
    c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts, spills, spans, report,
    grains,
):  # fmt: skip
    """`_evaluate_part` as a real call from the threaded loop: inlined into a `prange` body it
    ran 10 % slower at 10^5 disks (measured), as a call it runs the serial build."""
    _evaluate_part_of(c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts,
                      spills, spans, report, grains)  # fmt: skip


@inlined
def _evaluate_part_of(
    c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts, spills, spans, report,
    grains,
):  # fmt: skip
    """`_evaluate_part`, in a copy of its own for disks of one size
    (solver.grains.equal_sizes)."""
    if not has(grains.radius):
        _evaluate_part(c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts,
                       spills, spans, report, equal_sizes(grains))  # fmt: skip
    else:
        _evaluate_part(c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, prm, frc, counts,
                       spills, spans, report, grains)  # fmt: skip


@inlined
def _report(out, fx, fy, active, multi, overlaps, dissipated, max_overlap, max_pair, multi_overlap,
            onsets):  # fmt: skip
    """Fill the records.EVAL record `out`."""
    out.fx = fx
    out.fy = fy
    out.active = active
    out.multi = multi
    out.overlaps = overlaps
    out.dissipated = dissipated
    out.max_overlap = max_overlap
    out.max_pair = max_pair
    out.multi_overlap = multi_overlap
    out.onsets = onsets


@inlined
def _gather_part(c, n_parts, n_free, frc, counts, spills, spans, report, trq, spill_trq):
    """Add the lower parts' spills to the disks of part c, in part and list order."""
    lo, hi = part_bounds(n_free, n_parts, c)
    multi = False
    multi_overlap = False
    for q in range(c):
        first = spans[q].first
        for e in range(first, first + spans[q].count):
            spill = spills[e]
            k = spill.j
            if k < lo or k >= hi:
                continue
            frc[k, 0] += spill.fx
            frc[k, 1] += spill.fy
            gather_torque(trq, k, spill_trq, e)
            m_a, m_o = _count(counts[c, k], spill.active, spill.overlap)
            multi = multi or m_a
            multi_overlap = multi_overlap or m_o
    if multi:
        report.multi = 1
    if multi_overlap:
        report.multi_overlap = 1


@inlined
def _flag_walls(n_free, counts, report):
    """Wall disks counted twice or more over all parts set the flags of `report`."""
    for k in range(n_free, counts.shape[1]):
        active = 0
        overlapping = 0
        for q in range(counts.shape[0]):
            active += counts[q, k].active
            overlapping += counts[q, k].overlap
        if active >= 2:
            report.multi = 1
        if overlapping >= 2:
            report.multi_overlap = 1


@inlined
def _combine_parts(parts, out):
    """The parts' reports summed in part order into `out`."""
    first = parts[0]
    fx_top, fy_top, dissipated = first.fx, first.fy, first.dissipated
    max_overlap, max_pair = first.max_overlap, first.max_pair
    n_active, n_overlap = first.active, first.overlaps
    multi, multi_overlap, onsets = first.multi, first.multi_overlap, first.onsets
    for c in range(1, parts.shape[0]):
        part = parts[c]
        fx_top += part.fx
        fy_top += part.fy
        dissipated += part.dissipated
        if part.max_overlap > max_overlap:
            max_overlap = part.max_overlap
            max_pair = part.max_pair
        n_active += part.active
        n_overlap += part.overlaps
        multi = max(multi, part.multi)
        multi_overlap = max(multi_overlap, part.multi_overlap)
        onsets += part.onsets
    _report(
        out,
        fx_top,
        fy_top,
        n_active,
        multi,
        n_overlap,
        dissipated,
        max_overlap,
        max_pair,
        multi_overlap,
        onsets,
    )


@threaded_kernel
def _evaluate_parts(st, prm, ws, grains):
    """The evaluation part by part on threads; each part reports into `ws.parts`.

    The arrays leave their tuples before the `prange` loop: inside it, Numba drops writes
    made through an array held in a tuple.
    """
    pos, top, pair_i, pair_j, hist = st.pos, st.top, st.pair_i, st.pair_j, st.pair_hist
    frc, counts, spills, spans, parts = ws.frc, ws.counts, ws.spills, ws.spans, ws.parts
    trq, spill_trq = grains.trq, grains.spill_trq
    n_pairs = st.counters[0].n_pairs
    n_parts = prm.parts
    n_free = pos.shape[0]
    for c in prange(n_parts):
        _evaluate_part_call(c, n_parts, pos, top[0], pair_i, pair_j, n_pairs, hist, prm, frc,
                            counts, spills, spans, parts[c], grains)  # fmt: skip
    # part 0 receives nothing from other parts: its own counts are complete
    for c in prange(1, n_parts):
        _gather_part(c, n_parts, n_free, frc, counts, spills, spans, parts[c], trq, spill_trq)
    _flag_walls(n_free, counts, parts[0])


_evaluate_on_threads = threads_only(_evaluate_parts)


@inlined
def evaluate_forces(st, prm, ws, h, half):
    """Fill `ws.frc` (N, 2) [N] with the contact forces on the free disks (and, with friction,
    `ws.trq` with their torques), `ws.ev` with the evaluation's report, and advance every
    touched pair's history in `st.pair_hist` (and `st.pair_tan`).

    h [s] is the move since the last evaluation and `half` the shift from the velocities to
    the move's mean velocities (see solver.grains.tangential_force): only friction uses them.
    """
    grains = grains_of(st, ws, h, half)
    if prm.parts == 1:
        n_pairs = st.counters[0].n_pairs
        _evaluate_part_of(0, 1, st.pos, st.top[0], st.pair_i, st.pair_j, n_pairs, st.pair_hist,
                          prm, ws.frc, ws.counts, ws.spills, ws.spans, ws.ev[0],
                          grains)  # fmt: skip
    else:
        _evaluate_on_threads(ws.threads, st, prm, ws, grains)
        _combine_parts(ws.parts, ws.ev[0])


@kernel
def stored_elastic_energy(st, prm):
    """Energy the contacts would return if unloaded now (solver.contact.stored_energy), and
    with friction that of the tangential springs, k_t xi^2 / 2 [J]."""
    total = 0.0
    hist, pair_i, pair_j = st.pair_hist, st.pair_i, st.pair_j
    n_free = st.pos.shape[0]
    n_pairs = st.counters[0].n_pairs
    for p in range(n_pairs):
        h = hist[p]
        if h.s1 < prm.reach:  # within reach at the last evaluation
            reach, k1, k2, _ = pair_law(st.radius, pair_i[p], pair_j[p], n_free, prm.d, prm.k1,
                                        prm.k2, prm.k_t)  # fmt: skip
            total += stored_energy(h.f, h.s1, prm.law, reach, k1, k2)
    return total + tangential_energy(st.pair_tan, st.omega, pair_i, pair_j, st.radius, n_free,
                                     n_pairs, prm)  # fmt: skip
