"""The cell grid of the event-driven method for large scenes, and the bodies' own clocks.

The cell is cut into `ncx` x `ncy` cells at least one diameter wide and high: x periodic
over the period, y from the floor row's centres to the ceiling. A disk in a cell can touch
only disks of the 3 x 3 cells around it, the floor row only from the bottom row of cells.
Each cell's disks are a doubly linked list (`head`, `after`, `before`); a disk changes cell
at a crossing event, by the edge it crosses (never from a rounded position, so that it
cannot flicker between two cells).

Every free disk keeps its own clock: `pos` and `vel` of the state hold it at `t_disk[i]`,
and a disk is flown to the present only when an event or a sample needs it. That is what
keeps the cost of a collision independent of the number of disks.
"""

import math

from ..events import add_disk
from ..geometry import min_image, wrap
from ..jit import inlined

#: crossing directions of a disk's cell
RIGHT = 0
LEFT = 1
UP = 2
DOWN = 3


@inlined
def cell_of(x, y, cw, ch, ncx, ncy):
    """(column, row) of the cell holding (x, y) [m], clamped into the grid."""
    cx = min(max(int(x / cw), 0), ncx - 1)
    cy = min(max(int(y / ch), 0), ncy - 1)
    return cx, cy


@inlined
def insert(grid, i, cx, cy):
    """Put disk i at the head of cell (cx, cy)'s list."""
    c = cy * grid.ncx + cx
    first = grid.head[c]
    grid.after[i] = first
    grid.before[i] = -1
    if first >= 0:
        grid.before[first] = i
    grid.head[c] = i
    grid.cell_x[i] = cx
    grid.cell_y[i] = cy


@inlined
def remove(grid, i):
    """Take disk i out of its cell's list."""
    c = grid.cell_y[i] * grid.ncx + grid.cell_x[i]
    a = grid.after[i]
    b = grid.before[i]
    if b >= 0:
        grid.after[b] = a
    else:
        grid.head[c] = a
    if a >= 0:
        grid.before[a] = b


@inlined
def fill_grid(grid, pos):
    """Every disk into the cell of its position, in disk order (a call's fresh start)."""
    for c in range(grid.head.shape[0]):
        grid.head[c] = -1
    for i in range(pos.shape[0]):
        cx, cy = cell_of(pos[i, 0], pos[i, 1], grid.cw, grid.ch, grid.ncx, grid.ncy)
        insert(grid, i, cx, cy)


@inlined
def _edge_time_x(x, vx, cx, cw, period):
    """Time [s] until a disk at x moving at vx reaches the edge of column cx it heads for."""
    if vx > 0.0:
        return max(min_image((cx + 1) * cw - x, period) / vx, 0.0)
    if vx < 0.0:
        return max(min_image(x - cx * cw, period) / -vx, 0.0)
    return math.inf


@inlined
def _up_time(y, vy, edge, g):
    """Time [s] until height y [m], rising at vy under gravity g >= 0, passes `edge`
    upwards (at once if it is above the edge already and rising)."""
    if vy <= 0.0:
        return math.inf
    if g == 0.0:
        return max((edge - y) / vy, 0.0)
    disc = vy * vy - 2.0 * g * (edge - y)
    if disc < 0.0:
        return math.inf
    return max((vy - math.sqrt(disc)) / g, 0.0)


@inlined
def _down_time(y, vy, edge, g):
    """Time [s] until height y [m] (vertical speed vy, gravity g >= 0) passes `edge`
    downwards (at once if it is below the edge already and does not rise above it)."""
    if g == 0.0:
        return max((y - edge) / -vy, 0.0) if vy < 0.0 else math.inf
    disc = vy * vy + 2.0 * g * (y - edge)
    if disc < 0.0:
        return 0.0
    return max((vy + math.sqrt(disc)) / g, 0.0)


@inlined
def crossing(x, y, vx, vy, cx, cy, grid, g, period):
    """(time [s], direction) of the next crossing of a disk's cell edges."""
    t = _edge_time_x(x, vx, cx, grid.cw, period)
    direction = RIGHT if vx > 0.0 else LEFT
    t_up = _up_time(y, vy, (cy + 1) * grid.ch, g)
    if t_up < t:
        t, direction = t_up, UP
    t_down = _down_time(y, vy, cy * grid.ch, g)
    if t_down < t:
        t, direction = t_down, DOWN
    return t, direction


@inlined
def cross(grid, i, direction):
    """Disk i into the neighbouring cell across edge `direction`; False when that leaves the
    grid (below the floor row's centres or above the ceiling)."""
    cx = grid.cell_x[i]
    cy = grid.cell_y[i]
    if direction == RIGHT:
        cx = cx + 1 if cx + 1 < grid.ncx else 0
    elif direction == LEFT:
        cx = cx - 1 if cx > 0 else grid.ncx - 1
    elif direction == UP:
        cy += 1
    else:
        cy -= 1
    if cy < 0 or cy >= grid.ncy:
        return False
    remove(grid, i)
    insert(grid, i, cx, cy)
    return True


@inlined
def disk_at(pos, vel, t_disk, i, t, g):
    """Where free disk i is at time t [s]: (x unwrapped, y [m], vy [m/s])."""
    tau = t - t_disk[i]
    vy = vel[i, 1]
    return pos[i, 0] + vel[i, 0] * tau, pos[i, 1] + (vy - 0.5 * g * tau) * tau, vy - g * tau


@inlined
def fly_disk(pos, vel, t_disk, i, t, g, period):
    """Fly free disk i to time t [s] along its parabola; returns its drop in height [m]."""
    tau = t - t_disk[i]
    if tau == 0.0:
        return 0.0
    vy = vel[i, 1]
    dy = (vy - 0.5 * g * tau) * tau
    pos[i, 0] = wrap(pos[i, 0] + vel[i, 0] * tau, period)
    pos[i, 1] += dy
    vel[i, 1] = vy - g * tau
    t_disk[i] = t
    return dy


@inlined
def sample_lazy(pos, vel, t_disk, profile, weight, bin_h, t, g, d):
    """Add every disk (all of diameter d [m]) as it is at time t [s], weighted by `weight`
    [s], to the y bins (solver.events.sample_profile for disks on their own clocks)."""
    for i in range(pos.shape[0]):
        _, y, vy = disk_at(pos, vel, t_disk, i, t, g)
        add_disk(profile, y, 0.5 * d, vel[i, 0], vy, weight, bin_h)
