"""What the kinematics tests share: values for a drawn figure, and world matrices by a plain product."""

import numpy as np
from hypothesis import strategies as st

from trackcore.kinematics import local_matrices


def values_for(figure, frames):
    """A strategy of (frames, dofs) value arrays for ``figure``, each value in [-3, 3]."""
    size = frames * len(figure.dofs)
    return st.lists(st.floats(-3, 3), min_size=size, max_size=size).map(
        lambda flat: np.array(flat).reshape(frames, len(figure.dofs)))


def world_by_products(figure, values):
    """World matrices (F, N, 4, 4) as parent world times local matrix, node by node."""
    local = local_matrices(figure, values)
    world = np.empty_like(local)
    for i, parent in enumerate(figure.parent):
        world[:, i] = local[:, i] if parent < 0 else world[:, parent] @ local[:, i]
    return world
