"""Reading Wavefront OBJ meshes: vertex positions and faces (polygons split into triangle fans)."""

import numpy as np

from trackcore.errors import FormatError
from trackcore.formats import read_bytes


def read(path):
    """(vertices (V, 3) float, faces (T, 3) int) of an OBJ file; texture and normal indices are ignored."""
    vertices, faces = [], []
    lines = read_bytes(path).decode("utf-8", errors="replace").splitlines()
    for number, line in enumerate(lines, 1):
        fields = line.split("#", 1)[0].split()
        if not fields:
            continue
        try:
            if fields[0] == "v":
                vertices.append([float(x) for x in fields[1:4]])
                if len(vertices[-1]) != 3:
                    raise ValueError("a vertex needs x y z")
            elif fields[0] == "f":
                corners = [int(f.split("/")[0]) for f in fields[1:]]
                corners = [c - 1 if c > 0 else len(vertices) + c for c in corners]
                if len(corners) < 3 or not all(0 <= c < len(vertices) for c in corners):
                    raise ValueError("a face needs 3 or more existing vertices")
                faces.extend([corners[0], corners[k], corners[k + 1]] for k in range(1, len(corners) - 1))
        except ValueError as error:
            raise FormatError(str(error), path, number) from None
    if not vertices or not faces:
        raise FormatError("no vertices or no faces", path)
    return np.array(vertices, dtype=float), np.array(faces, dtype=np.int64)
