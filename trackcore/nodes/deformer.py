"""The deformer node: binds a mesh to each skeleton it hears and publishes the deformed mesh per frame.

On a skeleton: ``meshdef/<figure>`` once (retained, so the broker replays it), made of the
given OBJ mesh or of the procedural capsule skin. On each frame: ``mesh/<figure>`` with
the vertices of that pose. Frames come through a conflated socket, so a deformer that
falls behind skips to the newest pose instead of lagging.
"""

from trackcore.bus import messages
from trackcore.hierarchy import Hierarchy
from trackcore.nodes import skin


class Deformer:
    """Turns frames into meshes on ``publisher``; ``mesh`` is (vertices, faces) or None for capsules."""

    def __init__(self, publisher, mesh=None, sides=12, rings=8):
        self.publisher = publisher
        self.mesh = mesh
        self.shape = dict(sides=sides, rings=rings)
        self.skins = {}
        self.deformed = 0

    def handle(self, message):
        if message.kind == "skeleton":
            hierarchy = Hierarchy.from_dict(message["hierarchy"])
            vertices, faces = self.mesh or skin.capsules(hierarchy, **self.shape)
            bound = skin.bind(hierarchy, vertices, faces)
            self.skins[message.name] = (message["layout"], bound)
            self.publisher.send(f"meshdef/{message.name}",
                                messages.meshdef(message.name, message["layout"], bound.vertices, bound.faces),
                                retain=True)
        elif message.kind == "frame" and message.name in self.skins:
            layout, bound = self.skins[message.name]
            if message["layout"] == layout:
                vertices = bound.deform(messages.values_of(message))
                self.publisher.send(f"mesh/{message.name}",
                                    messages.mesh(message.name, message["n"], message["t"], vertices))
                self.deformed += 1
