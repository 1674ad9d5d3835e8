"""Rotations about unit axes, the one kernel forward kinematics and the IK chains share.

A JOINT turns about a unit axis of its own frame. Most axes are a signed x, y or z (every
BVH channel, the humanoid's joints): such a rotation is two cosines and a sine in fixed
places, which the hot paths write directly. Any other axis goes through Rodrigues'
formula R = a a^T + cos (I - a a^T) + sin [a]x.
"""

import numpy as np


def cardinal_axes(axes):
    """For unit ``axes`` (K, 3): which are a signed x, y or z (K,) bool, which one (K,) and its sign (K,)."""
    axes = np.asarray(axes, dtype=float).reshape(-1, 3)
    which = np.argmax(np.abs(axes), axis=1)
    return np.count_nonzero(axes, axis=1) == 1, which, np.sign(axes[np.arange(which.size), which])


def cross_matrices(axes):
    """The cross-product matrices [a]x (K, 3, 3) of vectors (K, 3): [a]x v = a x v."""
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    out = np.zeros((a.shape[0], 3, 3))
    out[:, 0, 1], out[:, 0, 2], out[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
    return out - np.swapaxes(out, 1, 2)


def rodrigues_terms(axes):
    """The constant parts of Rodrigues' formula for unit ``axes`` (K, 3): a a^T, I - a a^T and [a]x."""
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    outer = a[:, :, None] * a[:, None, :]
    return outer, np.eye(3) - outer, cross_matrices(a)


def axis_rotations(axes, angles):
    """Rotation matrices about unit ``axes`` (K, 3) by ``angles`` (K, F): (K, F, 3, 3)."""
    angles = np.asarray(angles, dtype=float)
    out = np.zeros(angles.shape + (3, 3))
    cos, sin = np.cos(angles), np.sin(angles)
    cardinal, which, sign = cardinal_axes(axes)
    for a in range(3):
        rows = np.nonzero(cardinal & (which == a))[0]
        if rows.size:
            b, c = (a + 1) % 3, (a + 2) % 3
            s = sin[rows] * sign[rows, None]
            out[rows, :, a, a] = 1.0
            out[rows, :, b, b] = cos[rows]
            out[rows, :, c, c] = cos[rows]
            out[rows, :, b, c] = -s
            out[rows, :, c, b] = s
    general = np.nonzero(~cardinal)[0]
    if general.size:
        outer, across, cross = rodrigues_terms(np.asarray(axes, dtype=float)[general])
        c, s = cos[general, :, None, None], sin[general, :, None, None]
        out[general] = outer[:, None] + c * across[:, None] + s * cross[:, None]
    return out
