"""Python's cyclic garbage collector held off while a figure's objects are made or written out.

Reading or writing a wide figure makes objects in the hundreds of thousands (joints, nodes,
channels, the plain data of a file) and no reference cycles; each collection the allocations
trigger walks every live object, which made the reading of 20,000 joints cost twice as much per
joint as of 1,000.
"""

import gc


class paused:
    """A context in which the cyclic collector does not run (it runs again after, if it ran before)."""

    def __enter__(self):
        self.enabled = gc.isenabled()
        gc.disable()
        return self

    def __exit__(self, *exc):
        if self.enabled:
            gc.enable()
