"""Processes on the bus: player, recorder, generator runner, deformer, supervisor (and the viewer)."""
