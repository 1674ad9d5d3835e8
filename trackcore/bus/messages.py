"""The fields of each message type, built from plain values (common fields are the publisher's).

These builders take arrays and dicts, not model objects, so the bus stays below the
nodes; ``hierarchy`` is the dict of :meth:`trackcore.hierarchy.Hierarchy.to_dict`.
"""

import hashlib

import msgpack
import numpy as np


def layout(dofs, hierarchy):
    """The layout hash of a skeleton: 16 hex digits of SHA-256 over its DOF names and hierarchy."""
    digest = hashlib.sha256(msgpack.packb([list(dofs), hierarchy], use_bin_type=True))
    return digest.hexdigest()[:16]


def skeleton(figure, dofs, hierarchy, rate):
    """Fields of ``skeleton/<figure>``: what a subscriber needs to decode that figure's frames."""
    dofs = [str(name) for name in dofs]
    return {"figure": figure, "dofs": dofs, "layout": layout(dofs, hierarchy),
            "hierarchy": hierarchy, "rate": float(rate)}


def frame(figure, layout_hash, n, t, values, velocities=None):
    """Fields of ``frame/<figure>``: one pose, values little-endian float64 in ``dofs`` order."""
    fields = {"figure": figure, "layout": layout_hash, "n": int(n), "t": float(t),
              "values": np.ascontiguousarray(values, dtype="<f8").tobytes()}
    if velocities is not None:
        fields["velocities"] = np.ascontiguousarray(velocities, dtype="<f8").tobytes()
    return fields


def values_of(message, key="values"):
    """The float64 array carried by a frame message (a read-only view of its bytes)."""
    return np.frombuffer(message[key], dtype="<f8")


def meshdef(figure, layout_hash, vertices, faces):
    """Fields of ``meshdef/<figure>``: rest vertices (float32 triples) and triangles (uint32)."""
    return {"figure": figure, "layout": layout_hash,
            "vertices": np.ascontiguousarray(vertices, dtype="<f4").tobytes(),
            "faces": np.ascontiguousarray(faces, dtype="<u4").tobytes()}


def mesh(figure, n, t, vertices):
    """Fields of ``mesh/<figure>``: deformed vertices of frame ``n``, float32 triples."""
    return {"figure": figure, "n": int(n), "t": float(t),
            "vertices": np.ascontiguousarray(vertices, dtype="<f4").tobytes()}


def control(**params):
    """Fields of ``control/<node>``: parameters to set on a running node."""
    return {"set": params}


def heartbeat(node, pid, uptime, state, stats=None):
    """Fields of ``heartbeat/<node>``, sent once a second."""
    fields = {"node": node, "pid": int(pid), "uptime": float(uptime), "state": state}
    if stats:
        fields["stats"] = dict(stats)
    return fields
