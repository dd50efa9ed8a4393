"""The event-driven method for hard disks: exact flights between instantaneous collisions.

`predict`: when two bodies in free flight first touch, and a listed pair of the scene
(flights, wall rows, periodic images).
`collide`: the velocities after a collision, applied to the state, and the collapse guard.
`calendar`: each body's next event in a binary heap.
`loop`, `cell_loop`: the event loops over all listed pairs (narrow scenes) and in cells
(`cells`); `method`: the method as a run calls it.
"""
