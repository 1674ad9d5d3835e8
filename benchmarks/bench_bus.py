"""Bus benchmarks: trackcore's broker and helpers against bare pyzmq + msgpack, measured in the same run.

    python benchmarks/bench_bus.py [--seconds S] [--rounds N] [--json]

Every figure is measured twice on the same path (publisher -> broker -> subscribers, one
process each, loopback TCP): once with trackcore (``Broker``, ``Publisher``, ``Subscriber``),
once with bare sockets (a ``zmq.proxy`` XSUB/XPUB broker, PUB and SUB sockets, msgpack).
Frames carry 60 joints (180 float64 DOFs). Targets (issue 6): latency p99 within 1.5x of
the baseline's, throughput at least 50 % of the baseline's, at 1 kHz no frame lost and the
broker under 35 % of one core, a late subscriber holding the skeleton within 2 ms, and
the deformer keeping up with 100 Hz frames for a 10,000-vertex mesh.

The bars are wall-clock figures, so on a machine whose load exceeds its cores they measure the
scheduler as much as the bus. The report therefore gives the load average before and after, and
beside the wall-clock figures what the load does not change: the CPU time the whole pipeline
spends per frame (trackcore against the baseline) and the deformer's CPU time per mesh (it keeps
up at 100 Hz on one core of its own if that is under 10 ms). A bar missed under load is still
reported missed (exit status 1), with that said beside it.
"""

import argparse
import json
import multiprocessing
import os
import signal
import socket
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DOFS = 180
FIGURE = "bench"
# subscribers end a run after 1.5 s without a frame, but wait this long for the first one (a
# publisher process can take seconds to start on a loaded machine)
FIRST_FRAME_WAIT = 60


def free_endpoint():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{probe.getsockname()[1]}"


def skeleton_fields():
    """A chain of 60 joints of 3 rotational DOFs each."""
    from trackcore.bus import messages
    from trackcore.hierarchy import ROTATIONAL, Hierarchy, Node, NodeType

    nodes = [Node("root")]
    for i in range(DOFS):
        axis = np.eye(3)[i % 3]
        nodes.append(Node(f"j{i // 3}.r{i % 3}", NodeType.JOINT, nodes[-1].name, (0, 0.1 * (i % 3 == 0), 0),
                          tuple(axis), ROTATIONAL))
    return messages.skeleton(FIGURE, Hierarchy(nodes, name=FIGURE), 120.0)


# -- brokers -----------------------------------------------------------------------------------
def trackcore_broker(pub, sub):
    from trackcore.bus import config
    from trackcore.bus.broker import Broker

    broker = Broker(config.load(pub, sub))
    signal.signal(signal.SIGTERM, lambda *_: broker.stop())
    broker.run()


def bare_broker(pub, sub):
    import zmq

    context = zmq.Context()
    frontend, backend = context.socket(zmq.XSUB), context.socket(zmq.XPUB)
    frontend.bind(pub)
    backend.bind(sub)
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    zmq.proxy(frontend, backend)


# -- publishers --------------------------------------------------------------------------------
def trackcore_publisher(pub, rate, seconds, up, ready, spent):
    from trackcore.bus import Publisher, config, messages

    skeleton = skeleton_fields()
    with Publisher("bench", config.load(pub, None), linger=2) as publisher:
        publisher.send(f"skeleton/{FIGURE}", skeleton, retain=True)
        publisher.wait_for_subscriber(f"frame/{FIGURE}", 30)
        up.set()
        ready.wait()
        values = np.zeros(DOFS)
        start = time.process_time()
        _paced(rate, seconds, lambda n: publisher.send(
            f"frame/{FIGURE}", messages.frame(FIGURE, skeleton["layout"], n, n / 120, values)))
        spent.put(time.process_time() - start)


def bare_publisher(pub, rate, seconds, up, ready, spent):
    import msgpack
    import zmq

    context = zmq.Context()
    socket_ = context.socket(zmq.XPUB)
    socket_.setsockopt(zmq.LINGER, 2000)
    socket_.connect(pub)
    while socket_.recv() != b"\x01frame/bench\0":  # as trackcore's publisher waits for a subscriber
        pass
    up.set()
    ready.wait()
    values = np.zeros(DOFS).tobytes()
    start = time.process_time()
    _paced(rate, seconds, lambda n: socket_.send(b"frame/bench\0" + msgpack.packb(
        {"n": n, "stamp": time.time_ns(), "values": values}, use_bin_type=True)))
    spent.put(time.process_time() - start)
    socket_.close()
    context.term()


def _paced(rate, seconds, send):
    start, n = time.monotonic(), 0
    while (now := time.monotonic()) - start < seconds:
        if rate:
            delay = start + n / rate - now
            if delay > 0:
                time.sleep(delay)
        send(n)
        n += 1


# -- subscribers -------------------------------------------------------------------------------
def trackcore_subscriber(sub, results, connected):
    from trackcore.bus import Subscriber, config

    with Subscriber([f"frame/{FIGURE}"], config.load(None, sub)) as subscriber:
        connected.release()
        begin, latencies, numbers = time.process_time(), [], []
        while (message := subscriber.recv(1.5 if numbers else FIRST_FRAME_WAIT)) is not None:
            if message.kind == "frame":
                latencies.append(time.time_ns() - message["stamp"])
                numbers.append((time.monotonic(), message["n"]))
        results.put({"latencies": latencies, "numbers": numbers, "lost": sum(subscriber.lost.values()),
                     "cpu": time.process_time() - begin})


def bare_subscriber(sub, results, connected):
    import msgpack
    import zmq

    context = zmq.Context()
    socket_ = context.socket(zmq.SUB)
    socket_.setsockopt(zmq.SUBSCRIBE, b"frame/bench\0")
    socket_.setsockopt(zmq.RCVHWM, 100000)
    socket_.connect(sub)
    connected.release()
    begin, latencies, numbers = time.process_time(), [], []
    while socket_.poll(1500 if numbers else FIRST_FRAME_WAIT * 1000):
        topic, _, body = socket_.recv().partition(b"\0")
        message = msgpack.unpackb(body)
        latencies.append(time.time_ns() - message["stamp"])
        numbers.append((time.monotonic(), message["n"]))
    results.put({"latencies": latencies, "numbers": numbers, "lost": None, "cpu": time.process_time() - begin})
    socket_.close()
    context.term()


# -- one run -----------------------------------------------------------------------------------
def cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run(kind, rate, seconds, subscribers):
    """Start broker, subscribers and publisher of ``kind``.

    Returns the subscribers' results and the CPU shares (of one core, over the timed run) of
    the broker and of all the pipeline's processes together.
    """
    spawn = multiprocessing.get_context("spawn")
    pub, sub = free_endpoint(), free_endpoint()
    broker = spawn.Process(target=globals()[f"{kind}_broker"], args=(pub, sub), daemon=True)
    broker.start()
    time.sleep(0.5)
    results, spent = spawn.Queue(), spawn.Queue()
    connected, up, ready = spawn.Semaphore(0), spawn.Event(), spawn.Event()
    readers = [spawn.Process(target=globals()[f"{kind}_subscriber"], args=(sub, results, connected))
               for _ in range(subscribers)]
    for reader in readers:
        reader.start()
    for _ in readers:
        connected.acquire()
    writer = spawn.Process(target=globals()[f"{kind}_publisher"], args=(pub, rate, seconds, up, ready, spent))
    writer.start()
    up.wait(60)
    time.sleep(0.5)
    cpu_before, started = cpu_seconds(broker.pid), time.monotonic()
    ready.set()
    writer.join()
    elapsed = time.monotonic() - started
    broker_cpu = cpu_seconds(broker.pid) - cpu_before
    outcome = [results.get(timeout=60) for _ in readers]
    everything = broker_cpu + spent.get(timeout=60) + sum(r["cpu"] for r in outcome)
    cpu = {"broker": broker_cpu / elapsed, "all": everything / elapsed, "seconds": everything}
    for reader in readers:
        reader.join()
    broker.terminate()
    broker.join()
    return outcome, cpu


def latency_p99(outcome):
    return float(np.percentile(np.concatenate([r["latencies"] for r in outcome]), 99)) / 1e6


def throughput(outcome):
    rates = []
    for result in outcome:
        stamps = [t for t, _ in result["numbers"]]
        if len(stamps) > 1:
            rates.append((len(stamps) - 1) / (stamps[-1] - stamps[0]))
    return float(np.mean(rates))


def late_join(samples=20):
    """Milliseconds from creating a subscriber to holding the skeleton the broker replays."""
    from trackcore.bus import Publisher, Subscriber, config

    spawn = multiprocessing.get_context("spawn")
    pub, sub = free_endpoint(), free_endpoint()
    broker = spawn.Process(target=trackcore_broker, args=(pub, sub), daemon=True)
    broker.start()
    time.sleep(1.0)
    times = []
    with Publisher("bench", config.load(pub, sub)) as publisher:
        publisher.wait_for_subscriber(f"skeleton/{FIGURE}", 5)
        publisher.send(f"skeleton/{FIGURE}", skeleton_fields(), retain=True)
        time.sleep(0.3)
        for _ in range(samples):
            start = time.perf_counter()
            with Subscriber([f"frame/{FIGURE}"], config.load(pub, sub)) as subscriber:
                while subscriber.recv(1.0) is None or FIGURE not in subscriber.skeletons:
                    pass
                times.append((time.perf_counter() - start) * 1000)
    broker.terminate()
    broker.join()
    return times


def deformer_rate(seconds):
    """A `track deform` process on a 60-bone figure with a 10,080-vertex capsule skin, fed at 100 Hz.

    Returns (frames sent, meshes received, deformer CPU share, deformer CPU seconds, vertices).
    """
    import subprocess

    from trackcore.bus import Publisher, Subscriber, config, messages

    spawn = multiprocessing.get_context("spawn")
    pub, sub = free_endpoint(), free_endpoint()
    broker = spawn.Process(target=trackcore_broker, args=(pub, sub), daemon=True)
    broker.start()
    env = {**os.environ, "TRACK_BUS_PUB": pub, "TRACK_BUS_SUB": sub}
    deformer = subprocess.Popen([sys.executable, "-m", "trackcore.cli", "deform", "--figure", FIGURE,
                                 "--sides", "12", "--rings", "6"], env=env)
    bus = config.load(pub, sub)
    skeleton = skeleton_fields()
    poses = np.random.default_rng(0).uniform(-0.3, 0.3, (100, DOFS))
    with Publisher("bench", bus) as publisher, Subscriber([f"mesh/{FIGURE}"], bus) as viewer:
        publisher.send(f"skeleton/{FIGURE}", skeleton, retain=True)
        deadline = time.monotonic() + 30
        while (message := viewer.recv(0.05)) is None or message.kind != "meshdef":
            publisher.beat()
            if time.monotonic() > deadline:
                raise RuntimeError("the deformer published no mesh definition within 30 s")
        vertices = len(message["vertices"]) // 12
        cpu_before, start, sent, received = cpu_seconds(deformer.pid), time.monotonic(), 0, 0
        while time.monotonic() - start < seconds:
            delay = start + sent / 100 - time.monotonic()
            if delay > 0:
                received += sum(1 for m in viewer.messages(delay) if m.kind == "mesh")
            publisher.send(f"frame/{FIGURE}", messages.frame(FIGURE, skeleton["layout"], sent, sent / 100,
                                                             poses[sent % 100]))
            sent += 1
        received += sum(1 for m in viewer.messages(0.5) if m.kind == "mesh")
        spent = cpu_seconds(deformer.pid) - cpu_before
        cpu = spent / (time.monotonic() - start)
    deformer.terminate()
    deformer.wait()
    broker.terminate()
    broker.join()
    return sent, received, cpu, spent, vertices


def measure(kind, seconds):
    """One round of the three timed figures for ``kind`` (bare or trackcore)."""
    figures = {}
    outcome, _ = run(kind, 120, seconds, 3)
    figures["p99_ms_120hz"] = latency_p99(outcome)
    outcome, cpu = run(kind, 0, seconds / 2, 1)
    figures["frames_per_s"] = throughput(outcome)
    figures["cpu_us_per_frame"] = cpu["seconds"] / len(outcome[0]["numbers"]) * 1e6
    outcome, cpu = run(kind, 1000, seconds, 3)
    expected = max(max(n for _, n in r["numbers"]) for r in outcome) + 1
    figures["1khz_missing"] = sum(expected - len(r["numbers"]) for r in outcome)
    figures["1khz_broker_cpu"] = cpu["broker"]
    figures["1khz_all_cpu"] = cpu["all"]
    if kind == "trackcore":
        figures["1khz_seq_gaps"] = sum(r["lost"] for r in outcome)
    return figures


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="length of each timed run (default 4)")
    parser.add_argument("--rounds", type=int, default=5,
                        help="rounds of bare and trackcore runs, interleaved; medians are reported (default 5)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0))
    load_before = os.getloadavg()[0]
    rounds = {"bare": [], "trackcore": []}
    for _ in range(args.rounds):
        for kind in rounds:
            rounds[kind].append(measure(kind, args.seconds))
    report = {}
    for kind, results in rounds.items():
        for key in results[0]:
            values = [r[key] for r in results]
            report[f"{kind}_{key}"] = max(values) if key.endswith(("missing", "gaps")) else float(np.median(values))
    joins = late_join()
    sent, meshes, deform_cpu, deform_seconds, vertices = deformer_rate(args.seconds)
    report.update(deform_frames=sent, deform_meshes=meshes, deform_cpu=deform_cpu, deform_vertices=vertices,
                  deform_cpu_ms_per_mesh=deform_seconds / max(meshes, 1) * 1000)
    report.update(cores=cores, load_before=load_before, load_after=os.getloadavg()[0])
    loaded = max(report["load_before"], report["load_after"]) > cores
    report["late_join_ms_median"] = float(np.median(joins))
    report["late_join_ms_p90"] = float(np.percentile(joins, 90))
    report["late_join_ms_max"] = float(max(joins))
    report["latency_p99_ratio"] = report["trackcore_p99_ms_120hz"] / report["bare_p99_ms_120hz"]
    report["throughput_ratio"] = report["trackcore_frames_per_s"] / report["bare_frames_per_s"]
    report["cpu_per_frame_ratio"] = report["trackcore_cpu_us_per_frame"] / report["bare_cpu_us_per_frame"]
    met = {
        "latency": report["latency_p99_ratio"] <= 1.5,
        "throughput": report["throughput_ratio"] >= 0.5,
        "1khz": report["trackcore_1khz_missing"] == 0 and report["trackcore_1khz_broker_cpu"] <= 0.35,
        "late_join": report["late_join_ms_median"] <= 2.0,
        "deformer": meshes >= 0.9 * sent,
    }
    report["bars_met"] = met
    report["loaded"] = loaded
    if args.json:
        print(json.dumps(report))
        return all(met.values())
    print(f"medians of {args.rounds} interleaved rounds ({args.seconds:g} s runs); losses are the worst round; "
          f"load average {report['load_before']:.1f} before, {report['load_after']:.1f} after, on {cores} cores")
    print(f"latency p99 at 120 Hz, 3 subscribers: {report['trackcore_p99_ms_120hz']:.3f} ms vs bare "
          f"{report['bare_p99_ms_120hz']:.3f} ms -> ratio {report['latency_p99_ratio']:.2f} (target <= 1.5)")
    print(f"throughput, 60-joint frames:          {report['trackcore_frames_per_s']:.0f}/s vs bare "
          f"{report['bare_frames_per_s']:.0f}/s -> ratio {report['throughput_ratio']:.2f} (target >= 0.5); "
          f"CPU per frame, all processes: {report['trackcore_cpu_us_per_frame']:.0f} us vs bare "
          f"{report['bare_cpu_us_per_frame']:.0f} us -> ratio {report['cpu_per_frame_ratio']:.2f}")
    print(f"1 kHz, 3 subscribers:                 {report['trackcore_1khz_missing']} frames missing "
          f"({report['trackcore_1khz_seq_gaps']} seq gaps), broker {report['trackcore_1khz_broker_cpu']:.1%} "
          f"of a core, all 5 processes {report['trackcore_1khz_all_cpu']:.1%} (bare: "
          f"{report['bare_1khz_missing']} missing, {report['bare_1khz_broker_cpu']:.1%}, "
          f"{report['bare_1khz_all_cpu']:.1%}) (target: 0 lost, <= 35 %)")
    print(f"late subscriber holds the skeleton:   median {report['late_join_ms_median']:.2f} ms, "
          f"p90 {report['late_join_ms_p90']:.2f} ms, max {report['late_join_ms_max']:.2f} ms "
          f"over 20 joins (target <= 2 ms)")
    print(f"deformer, {vertices} vertices at 100 Hz:   {meshes} meshes for {sent} frames, "
          f"{deform_cpu:.0%} of a core, {report['deform_cpu_ms_per_mesh']:.1f} ms of CPU per mesh "
          f"(target: keeps up, at least 90 % of the frames meshed; on a core of its own it does while under 10 ms)")
    missed = [name for name, ok in met.items() if not ok]
    print("all bars met" if not missed else f"bars missed: {', '.join(missed)}")
    if loaded and missed:
        print(f"the machine was loaded (load average above its {cores} cores): the wall-clock bars measure the "
              "scheduler as much as the bus here; the CPU figures above do not depend on the load")
    return not missed


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
