"""IK benchmark: a 7-joint chain, random reachable position targets, trackcore vs ikpy.

Both solvers start from the rest pose and get the same targets (the tip's position at
random joint values within the limits), in the same run, taking turns on chunks of ten
targets; a target is reached when the tip ends within 1 micrometre of it (checked by
each library's forward kinematics, outside the timing). Prints the reach rates, solves per second, and
their ratio. Run: ``python benchmarks/bench_ik.py [--targets 200] [--seed 1]``.
"""

import argparse
import sys
import time

import numpy as np

from trackcore.hierarchy import ROTATIONAL, Hierarchy, Node, NodeType
from trackcore.ik import solve
from trackcore.jacobian import Chain
from trackcore.kinematics import positions

AXES = [(0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1)]
LINKS = [0.0, 0.3, 0.0, 0.3, 0.0, 0.25, 0.0]  # offset of each joint from the previous one, along z
TIP = 0.1
LIMIT = 2.9  # radians, every joint
REACH = 1e-6


def figure():
    nodes, parent = [], None
    for k, (axis, length) in enumerate(zip(AXES, LINKS)):
        nodes.append(Node(f"j{k}", NodeType.JOINT, parent, (0, 0, length), axis, ROTATIONAL, (-LIMIT, LIMIT)))
        parent = f"j{k}"
    nodes.append(Node("tip", NodeType.NEUTRAL, parent, (0, 0, TIP)))
    return Hierarchy(nodes)


def ikpy_chain():
    from ikpy.chain import Chain as IkpyChain
    from ikpy.link import OriginLink, URDFLink

    links = [OriginLink()]
    for k, (axis, length) in enumerate(zip(AXES, LINKS)):
        links.append(URDFLink(name=f"j{k}", origin_translation=[0, 0, length], origin_orientation=[0, 0, 0],
                              rotation=axis, bounds=(-LIMIT, LIMIT)))
    links.append(URDFLink(name="tip", origin_translation=[0, 0, TIP], origin_orientation=[0, 0, 0],
                          joint_type="fixed"))
    return IkpyChain(links, active_links_mask=[False] + [True] * len(AXES) + [False])


def solvers(hierarchy):
    """For trackcore and ikpy: (solve(target) -> solution, tip(solution) -> position), one target at a time."""
    chain = Chain(hierarchy, "j0", ["tip"])
    start = np.zeros(chain.size)
    reference = ikpy_chain()
    return {
        "trackcore": (lambda target: solve(chain, target[None], start, tolerance=REACH).values,
                      lambda values: positions(hierarchy, values[None], ["tip"])[0, 0]),
        "ikpy": (reference.inverse_kinematics, lambda values: reference.forward_kinematics(values)[:3, 3]),
    }


def race(contenders, targets, chunk=10):
    """Seconds spent solving and tip errors per solver, the solvers taking turns on chunks of
    targets so that both see the same machine load (the benchmark runs beside other work)."""
    seconds = {name: 0.0 for name in contenders}
    found = {name: [] for name in contenders}
    for solve_one, _ in contenders.values():  # warm up
        solve_one(targets[0])
    for first in range(0, len(targets), chunk):
        for name, (solve_one, _) in contenders.items():
            began = time.perf_counter()
            found[name].extend(solve_one(target) for target in targets[first:first + chunk])
            seconds[name] += time.perf_counter() - began
    errors = {name: np.linalg.norm(np.array([tip(s) for s in found[name]]) - targets, axis=1)
              for name, (_, tip) in contenders.items()}
    return seconds, errors


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    hierarchy = figure()
    rng = np.random.default_rng(args.seed)
    wanted = rng.uniform(-LIMIT, LIMIT, size=(args.targets, len(AXES)))
    targets = positions(hierarchy, wanted, ["tip"])[:, 0]
    seconds, errors = race(solvers(hierarchy), targets)
    ours_s, ours_err, theirs_s, theirs_err = seconds["trackcore"], errors["trackcore"], seconds["ikpy"], errors["ikpy"]
    ours_rate, theirs_rate = args.targets / ours_s, args.targets / theirs_s
    print(f"7-joint chain, {args.targets} random reachable targets from the rest pose, reached = within 1 um")
    print(f"trackcore: reached {np.mean(ours_err <= REACH):7.1%}  worst {ours_err.max():.2e}  "
          f"{ours_rate:9.1f} solves/s")
    print(f"ikpy     : reached {np.mean(theirs_err <= REACH):7.1%}  worst {theirs_err.max():.2e}  "
          f"{theirs_rate:9.1f} solves/s (default solver)")
    print(f"ratio    : trackcore solves {ours_rate / theirs_rate:.1f}x as many targets per second as ikpy")
    return 0


if __name__ == "__main__":
    sys.exit(main())
