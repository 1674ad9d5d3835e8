"""The batch verbs on a folder: a Dask distributed cluster gives every file's result and every output byte
for byte as the local processes do, a bad file never stops the batch, a lost worker's files are run again,
and --resume runs only what is not done."""

import json
import os
import signal
from functools import partial

import pytest

from trackcore.cli import main
from trackcore.display import resolve_tolerance

try:
    from distributed import Client, LocalCluster
except ImportError:  # the cluster extra; under CI its absence is a failure
    if os.environ.get("CI"):
        raise
    pytest.skip("dask distributed is not installed: pip install -e '.[cluster]'", allow_module_level=True)

FILES = ["walk01_zxy.bvh", "simple_2joint.bvh", "sinusoidal_4joint.bvh", "bvhio_example.bvh", "cmu_rest_1frame.bvh",
         "cmu_mixed_line_endings.bvh", "zero_frames.bvh"]
FEET = "LeftFoot,RightFoot,LeftFoot.end,RightFoot.end"
VERBS = {"compress": ["--tolerance", "1%"], "convert": ["--to", ".trk"],
         "correct": ["--floor", "0.5", "--effectors", FEET]}


@pytest.fixture(scope="module")
def library(bvh_dir, tmp_path_factory):
    """A folder of the shared files (one in a subfolder) and a broken one."""
    root = tmp_path_factory.mktemp("library")
    (root / "takes").mkdir()
    for k, name in enumerate(FILES):
        (root / ("takes" if k % 2 else ".") / name).write_bytes((bvh_dir / name).read_bytes())
    (root / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n")
    return root


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=3, threads_per_worker=1, processes=False, dashboard_address=":0",
                      protocol="tcp") as running:
        yield running


def run_verb(capsys, verb, *arguments):
    code = main([verb, *map(str, arguments), *VERBS[verb], "--json"])
    report = json.loads(capsys.readouterr().out)
    return code, report


def outputs(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def per_file(report, folder):
    """Each file's record without its timing and with its output relative to the output folder."""
    records = {}
    for record in report["files"]:
        record = {k: v for k, v in record.items() if k != "elapsed_s"}
        record["output"] = os.path.relpath(record["output"], folder)
        records[record.pop("input")] = record
    return records


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_a_cluster_writes_what_local_processes_write(library, cluster, tmp_path, capsys, verb):
    local, remote = tmp_path / "local", tmp_path / "remote"
    local_code, local_report = run_verb(capsys, verb, library, local, "--jobs", "2")
    remote_code, remote_report = run_verb(capsys, verb, library, remote, "--scheduler", cluster.scheduler_address)
    assert local_code == remote_code == 1  # the broken file fails, and only it stops nothing
    assert per_file(local_report, local) == per_file(remote_report, remote)
    assert remote_report["count"] == len(FILES) + 1
    failed = {os.path.basename(k) for k, v in per_file(remote_report, remote).items() if v["status"] != "ok"}
    # correct needs the feet: only walk01_zxy and bvhio_example name all four; a missing one fails that file alone
    assert failed == ({"broken.bvh"} if verb != "correct" else {"broken.bvh", *FILES} - {"walk01_zxy.bvh",
                                                                                          "bvhio_example.bvh"})
    statuses = {os.path.basename(k): v["status"] for k, v in per_file(remote_report, remote).items()}
    assert outputs(local) == outputs(remote) and len(outputs(remote)) == sum(s == "ok" for s in statuses.values())


def test_resume_runs_only_what_is_not_done(library, cluster, tmp_path, capsys):
    out = tmp_path / "out"
    run_verb(capsys, "convert", library, out, "--jobs", "1")
    written = outputs(out)
    lost = out / "takes" / "simple_2joint.trk"
    lost.unlink()
    code, report = run_verb(capsys, "convert", library, out, "--scheduler", cluster.scheduler_address, "--resume")
    status = {os.path.basename(r["input"]): r["status"] for r in report["files"]}
    assert code == 1 and status["simple_2joint.bvh"] == "ok" and status["broken.bvh"] == "error"
    assert sorted(n for n, s in status.items() if s == "done") == sorted(
        n for n in FILES if (n != "simple_2joint.bvh" and status[n] != "error"))
    assert report["done_before"] == len(written) - 1
    assert outputs(out) == written


def test_a_lost_workers_files_run_again_on_another(library, bvh_dir, tmp_path):
    from trackcore.commands.compress import compress_file
    from trackcore.library import run_library

    many = tmp_path / "library"  # enough work that a worker still holds files when the first one is done
    for k in range(6):
        (many / f"copy{k}").mkdir(parents=True)
        (many / f"copy{k}" / "cmu.bvh").write_bytes((bvh_dir / "cmu_mixed_line_endings.bvh").read_bytes())
    for path in library.rglob("*.bvh"):
        (many / path.relative_to(library)).parent.mkdir(parents=True, exist_ok=True)
        (many / path.relative_to(library)).write_bytes(path.read_bytes())
    job = partial(compress_file, bound=partial(resolve_tolerance, spec="1%", metric="position"))
    expected = {r.input: (r.status, r.error) for r in run_library(job, many, tmp_path / "local", ".trk", jobs=1)}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster, set_as_default=False) as client:
        client.wait_for_workers(2)
        pids = client.run(os.getpid)
        killed = []

        def kill_a_busy_worker(done, total, result):
            busy = [(worker, held) for worker, held in client.processing().items() if held]
            if not killed and busy:
                killed.append(max(busy, key=lambda item: len(item[1])))
                os.kill(pids[killed[0][0]], signal.SIGKILL)

        results = run_library(job, many, tmp_path / "remote", ".trk", scheduler=cluster.scheduler_address,
                              progress=kill_a_busy_worker)
    assert killed, "a worker was killed while it held files still to run"
    assert {r.input: (r.status, r.error) for r in results} == expected
    assert outputs(tmp_path / "local") == outputs(tmp_path / "remote")
