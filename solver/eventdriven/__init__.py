"""The event-driven method for hard disks: exact flights between instantaneous collisions.

`predict`: when two bodies in free flight first touch.
"""
