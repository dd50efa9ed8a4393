"""The compiled time loop: events up to a boundary, with no Python per step, and its one
event per call for each integrator — a free-flight jump when the flow allows it, else a
fixed step. The time loop and the isolated collision (solver.collision) both advance with
these steps, so that both measure the same integrator.

`verlet_step` keeps the forces at the current positions from the step before; the 1988 step
evaluates them first, at the start of its step, as the thesis's program did. The loop stops
early, with a status code and its records.INFO record, when the run leaves the model's
validity.
"""

import math

from .codes import FAIL_LIST_OVERFLOW, INT_SNOFLO1988, INT_VERLET, OK
from .events import check_evaluation, end_step, jump_event, rebuild_or_fail
from .forces import evaluate_forces
from .integrate import accelerate_disks, accelerate_spins, kick_disks, move_bodies, top_acceleration
from .jit import inlined, internal, kernel
from .neighbours import list_is_stale, rebuild_list
from .ordering import sort_if_due


@inlined
def _jump_or_step(st, prm, ws, info, t, t_end):
    """A jump if one is due (returns True and its status), else the length h [s] of the next
    fixed step: dt, or what is left to the boundary (returns False, OK, h)."""
    jumped, status = jump_event(st, prm, ws, info, t, t_end)
    remaining = t_end - t
    return jumped, status, prm.dt if remaining > prm.dt else remaining


@inlined
def verlet_step(st, prm, ws, info, t_end):
    """A jump, or x += v h + a h^2/2; forces at the new x; v += (a + a_new) h / 2.

    A step whose list rebuild overflowed after its move is kept pending (`ws.pending`): the
    run grows the list and the next call finishes it, from its rebuild on. Returns a status
    code (codes.OK or a failure noted in `info`).
    """
    p = ws.pending[0]
    if p.pending:
        t, h, fx_old, fy_old = p.t, p.h, p.fx, p.fy
        dx_top, dy_top, g_work = p.dx, p.dy, p.g_work
        status = rebuild_or_fail(st, prm, ws, info, t)
        if status != OK:
            return status
        p.pending = False
    else:
        t = st.clock[0].t
        jumped, status, h = _jump_or_step(st, prm, ws, info, t, t_end)
        if jumped:
            return status
        top = st.top[0]
        fx_old = top.fx
        fy_old = top.fy
        dx_top, dy_top, g_work, stale = move_bodies(st, prm, h, False, ws.part_sums, ws.frc,
                                                    ws.threads)  # fmt: skip
        if stale:
            status = rebuild_or_fail(st, prm, ws, info, t)
            if status != OK:
                if status == FAIL_LIST_OVERFLOW:  # the bodies have moved: finish after growing
                    _keep_pending(ws.pending, t, h, fx_old, fy_old, dx_top, dy_top, g_work)
                return status
    # one call site: LLVM inlines the forces, the kick and the sums once
    return _verlet_forces_and_kick(st, prm, ws, info, t, h, t_end, fx_old, fy_old, dx_top,
                                   dy_top, g_work)  # fmt: skip


@internal
def _keep_pending(pending, t, h, fx_old, fy_old, dx_top, dy_top, g_work):
    """Note a Verlet step stopped after its move (a real call: the path is cold)."""
    p = pending[0]
    p.pending = True
    p.t, p.h, p.fx, p.fy = t, h, fx_old, fy_old
    p.dx, p.dy, p.g_work = dx_top, dy_top, g_work


@inlined
def _verlet_forces_and_kick(st, prm, ws, info, t, h, t_end, fx_old, fy_old, dx_top, dy_top,
                            g_work):  # fmt: skip
    """The rest of a Verlet step after its move (and list rebuild): forces at the new x,
    v += (a + a_new) h / 2, the block's work, the step's sums and checks."""
    top = st.top[0]
    evaluate_forces(st, prm, ws, h, 0.5 * h)
    ev = ws.ev[0]
    kick_disks(st, prm, ws, h)
    ay_top = top_acceleration(ev.fy, prm)
    top.vy += 0.5 * (top.ay + ay_top) * h
    top.ay = ay_top
    top.fx = ev.fx
    top.fy = ev.fy
    work = -0.5 * ((fx_old + ev.fx) * dx_top + (fy_old + ev.fy) * dy_top) + g_work
    status = check_evaluation(st, ws, info, t)
    if status != OK:
        return status
    return end_step(st, prm, ws, info, t, h, t_end, top.y, work)


@inlined
def _top_from_evaluation(st, prm, ws):
    """The top block's force [N] and acceleration [m/s^2] from the evaluation just made."""
    ev = ws.ev[0]
    top = st.top[0]
    top.ay = top_acceleration(ev.fy, prm)
    top.fx = ev.fx
    top.fy = ev.fy


@inlined
def start_of_step_forces(st, prm, ws, h, half):
    """Forces and accelerations of every body at the current positions, after a move of
    h [s] (see solver.forces.evaluate_forces for `half`)."""
    evaluate_forces(st, prm, ws, h, half)
    accelerate_disks(st, prm, ws)
    _top_from_evaluation(st, prm, ws)


@inlined
def snoflo1988_step(st, prm, ws, info, t_end):
    """Forces at the current x; then a jump, or x += v h + a h^2/2, v += a h.

    Returns a status code (codes.OK or a failure noted in `info`).
    """
    t = st.clock[0].t
    if ws.loop[0].stale:
        status = rebuild_or_fail(st, prm, ws, info, t)
        if status != OK:
            return status
    # the last move was a step of dt (or less, at a boundary: friction takes it as dt) made
    # with the accelerations still in st.acc, and the velocities already kicked by them
    evaluate_forces(st, prm, ws, prm.dt, -0.5 * prm.dt)
    accelerate_spins(st, prm, ws)  # the disks' accelerations are found in the move
    _top_from_evaluation(st, prm, ws)
    status = check_evaluation(st, ws, info, t)
    if status != OK:
        return status
    jumped, status, h = _jump_or_step(st, prm, ws, info, t, t_end)
    if jumped:
        return status
    top = st.top[0]
    y_eval = top.y
    dx_top, dy_top, g_work, ws.loop[0].stale = move_bodies(
        st, prm, h, True, ws.part_sums, ws.frc, ws.threads
    )
    top.vy += top.ay * h
    work = -(top.fx * dx_top + top.fy * dy_top) + g_work
    return end_step(st, prm, ws, info, t, h, t_end, y_eval, work)


@inlined
def _start_call(st, prm, ws):
    """The loop's flags at the start of a kernel call: whether the list is stale, no jump
    limit (unless a Verlet step is pending: it checks the limit its jump left)."""
    loop = ws.loop[0]
    loop.stale = prm.verlet_list and list_is_stale(st, prm)
    if not ws.pending[0].pending:
        loop.jump_limit = math.inf


@kernel
def advance_verlet(st, prm, ws, info, t_end, max_events):
    """`advance` with velocity Verlet."""
    _start_call(st, prm, ws)
    record = info[0]
    clock = st.clock[0]
    events = 0
    while clock.t < t_end and events < max_events:
        events += 1
        status = verlet_step(st, prm, ws, record, t_end)
        if status != OK:
            return status
    return OK


@kernel
def advance_snoflo1988(st, prm, ws, info, t_end, max_events):
    """`advance` with the 1988 scheme."""
    _start_call(st, prm, ws)
    record = info[0]
    clock = st.clock[0]
    events = 0
    while clock.t < t_end and events < max_events:
        events += 1
        status = snoflo1988_step(st, prm, ws, record, t_end)
        if status != OK:
            return status
    return OK


#: the compiled time loop of each integrator (codes.INT_*)
LOOPS = {INT_VERLET: advance_verlet, INT_SNOFLO1988: advance_snoflo1988}


def advance(st, prm, ws, info, t_end, max_events):
    """Run state `st` from its clock to t_end [s], or for max_events steps and jumps; returns
    a status code. Every array of `st` is updated in place; on a failure the loop stops where
    it failed and `info[0]` says where. The Verlet list is checked after every move, before
    forces are evaluated at the new positions, and rebuilt when some body has moved more
    than skin / 2.

    One compiled loop per integrator: a run compiles only its own, and a branch between the
    two inside one loop made the 1988 step 12 % slower on the thesis scene (measured).
    """
    return LOOPS[prm.integrator](st, prm, ws, info, t_end, max_events)


@kernel
def prime(st, prm, ws):
    """Prepare a fresh state: build the Verlet list, and for Verlet the forces at t = 0.

    Returns a status code (list overflow is the only failure).
    """
    if prm.verlet_list:
        sort_if_due(st, prm, ws)
        if rebuild_list(st, prm, ws) < 0:
            return FAIL_LIST_OVERFLOW
    if prm.integrator == INT_VERLET:
        start_of_step_forces(st, prm, ws, 0.0, 0.0)
        st.counters[0].overlaps = ws.ev[0].overlaps
    return OK
