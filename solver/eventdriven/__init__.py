"""The event-driven method for hard disks: exact flights between instantaneous collisions.

`predict`: when two bodies in free flight first touch.
`pairs`: the same for a listed pair of the scene (flights, wall rows, periodic images).
`collide`: the velocities after a collision, and the collapse guard's restitution.
`calendar`: each body's next event in a binary heap.
"""
