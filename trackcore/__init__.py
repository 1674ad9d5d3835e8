"""trackcore: design and correct the motion of articulated figures (after the TRACK system, 1994)."""

__version__ = "0.1.0"
