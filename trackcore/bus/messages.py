"""The fields of each message type (the common fields are added by the publisher)."""

import numpy as np

#: the ``state`` of a node's last heartbeat, sent as it closes: its retained messages go with it
GOODBYE = "gone"


def skeleton(figure, hierarchy, rate):
    """Fields of ``skeleton/<figure>`` for a :class:`~trackcore.hierarchy.Hierarchy`."""
    return {"figure": figure, "dofs": list(hierarchy.dofs), "layout": hierarchy.layout(),
            "hierarchy": hierarchy.to_dict(), "rate": float(rate)}


def frame(figure, layout_hash, n, t, values, velocities=None, keyed=None, targets=None):
    """Fields of ``frame/<figure>``: one pose, values little-endian float64 in ``dofs`` order.

    ``keyed`` (optional) flags, one per DOF, the DOFs whose track has a key at ``t``; ``targets``
    (optional) maps names to 4x4 world transforms the generator reaches for (the IK target).
    """
    fields = {"figure": figure, "layout": layout_hash, "n": int(n), "t": float(t),
              "values": np.ascontiguousarray(values, dtype="<f8").tobytes()}
    if velocities is not None:
        fields["velocities"] = np.ascontiguousarray(velocities, dtype="<f8").tobytes()
    if keyed is not None:
        fields["keyed"] = np.asarray(keyed, dtype=np.uint8).tobytes()
    if targets is not None:
        fields["targets"] = {name: np.ascontiguousarray(np.reshape(m, (4, 4)), dtype="<f8").tobytes()
                             for name, m in targets.items()}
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
