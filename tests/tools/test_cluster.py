# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``--scheduler`` (rugakit.render.cluster): frame bakes and a fit on a real ``dask.distributed.LocalCluster`` of two
worker processes, against the same commands run locally: byte-identical frames, the same fit, a worker killed in
the middle of a task, a bad address and a scheduler that goes away."""

from __future__ import annotations

import glob
import json
import os
import signal
import subprocess
import sys
import time

import pytest
from distributed import Client, LocalCluster

from clihelp import REPO, RUGA, ruga
from test_iqa import SKIN, one_line_error, tool

SCENE = "compress_sweep"  # a plane shortened over frames 1-9
FRAMES = "2:7"  # six frames, each deformed
RES = 48
SLOW_RES = 160


def _cluster() -> LocalCluster:
    """Two worker processes of one thread each, as docs/cluster.md starts them on a farm."""
    return LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)


@pytest.fixture(scope="module")
def cluster():
    with _cluster() as c, Client(c) as client:
        yield c, client


def _bake_args(out: str, res: int = RES, frames: str = FRAMES) -> list[str]:
    return ["bake", SCENE, "--shader", "ruga_wrinkles", "--res", str(res), "--frames", frames,
            "-o", f"height={out}/h.####.exr", "-o", f"compression={out}/c.####.exr"]


def _files(d) -> dict[str, bytes]:
    return {os.path.basename(p): open(p, "rb").read() for p in sorted(glob.glob(os.path.join(str(d), "*")))}


def _hidden(d) -> list[str]:
    """Temporary files atomic_output leaves if a writer dies (.NAME.*.tmp.exr)."""
    return glob.glob(os.path.join(str(d), ".*"))


@pytest.fixture(scope="module")
def local_frames(tmp_path_factory):
    d = tmp_path_factory.mktemp("local")
    proc = ruga(*_bake_args(str(d)))
    assert proc.returncode == 0, proc.stderr
    files = _files(d)
    assert len(files) == 12, sorted(files)
    return files


@pytest.fixture(scope="module")
def slow_local(tmp_path_factory):
    """The same frames at SLOW_RES, whose tasks take long enough to be caught running."""
    d = tmp_path_factory.mktemp("slow")
    proc = ruga(*_bake_args(str(d), SLOW_RES))
    assert proc.returncode == 0, proc.stderr
    return _files(d)


def test_cluster_bake_is_byte_identical(cluster, local_frames, tmp_path):
    """Six frames, two outputs, through the cluster: the same bytes as the local bake; a rerun skips them all."""
    c, _ = cluster
    proc = ruga(*_bake_args(str(tmp_path)), "--scheduler", c.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert _files(tmp_path) == local_frames
    assert not _hidden(tmp_path)
    again = ruga(*_bake_args(str(tmp_path)), "--scheduler", c.scheduler_address)
    assert again.returncode == 0, again.stderr
    assert again.stderr.count("done already, skipped") == 6, again.stderr


def _busy_worker_pid(client: Client) -> int | None:
    """The process id of a worker that is running a task now."""
    busy = [w for w, tasks in client.processing().items() if tasks]
    if not busy:
        return None
    return client.run(os.getpid, workers=busy[:1])[busy[0]]


def test_a_worker_killed_mid_task(cluster, slow_local, tmp_path):
    """A worker killed while it bakes: the scheduler hands its task to another, the run completes, every frame is
    byte-identical to a local bake and no temporary file is left."""
    c, client = cluster
    out = tmp_path
    proc = subprocess.Popen([RUGA, *_bake_args(str(out), SLOW_RES), "--scheduler", c.scheduler_address],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.time() + 120
    while killed is None and proc.poll() is None and time.time() < deadline:
        if glob.glob(str(out / "h.*.exr")):  # the workers have their sessions: now catch one baking
            pid = _busy_worker_pid(client)
            if pid:
                os.kill(pid, signal.SIGKILL)
                killed = pid
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=300)
    assert killed, "no worker was caught running a task"
    assert proc.returncode == 0, stderr
    assert _files(out) == slow_local
    assert not _hidden(out)
    client.wait_for_workers(2, timeout=120)  # the nanny restarts the killed worker for the next tests


def test_bad_address_is_one_clear_error(tmp_path):
    proc = ruga(*_bake_args(str(tmp_path)), "--scheduler", "tcp://127.0.0.1:9")
    one_line_error(proc, "bake", "tcp://127.0.0.1:9", "Dask scheduler")
    assert not _files(tmp_path) and not _hidden(tmp_path)


def test_scheduler_going_away_keeps_what_was_finished(slow_local, tmp_path):
    """The cluster shut down in the middle of a run: one clear error; the frames finished are whole (the same
    bytes as the local bake), nothing half-written is left, and a rerun on a new cluster finishes the rest."""
    c = _cluster()
    proc = subprocess.Popen([RUGA, *_bake_args(str(tmp_path), SLOW_RES), "--scheduler", c.scheduler_address],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not glob.glob(str(tmp_path / "c.*.exr")) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    c.close()
    stdout, stderr = proc.communicate(timeout=300)
    kept = _files(tmp_path)
    assert kept and all(slow_local[n] == b for n, b in kept.items())
    assert not _hidden(tmp_path)
    assert len(kept) < len(slow_local), "the cluster went away after the run had finished"
    one_line_error(subprocess.CompletedProcess(proc.args, proc.returncode, stdout, _errors(stderr)), "bake",
                   "went away", "rerun")
    with _cluster() as again:
        proc = ruga(*_bake_args(str(tmp_path), SLOW_RES), "--scheduler", again.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert _files(tmp_path) == slow_local


def _errors(stderr: str) -> str:
    """stderr less the progress lines, the renderer's notes and the workers' own log lines."""
    keep = [ln for ln in stderr.splitlines()
            if not ln.startswith(("ruga bake: [", "ruga: warning: frame", "/")) and " - distributed." not in ln]
    return "\n".join(keep)


def test_a_cluster_without_rugakit_is_one_clear_error(tmp_path):
    """A scheduler started without Ruga's package on its path (docs/cluster.md says to set PYTHONPATH) cannot
    unpickle the tasks: the head says so in one line and writes nothing."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    info = tmp_path / "scheduler.json"
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    sched = subprocess.Popen([dask, "scheduler", "--scheduler-file", str(info), "--port", "0", "--no-dashboard"],
                             env=env, cwd=str(tmp_path), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while not info.exists() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        out = tmp_path / "out"
        out.mkdir()
        proc = ruga(*_bake_args(str(out), 16, "2:3"), "--scheduler", address)
    finally:
        sched.terminate()
        sched.wait(30)
    one_line_error(subprocess.CompletedProcess(proc.args, proc.returncode, proc.stdout, _errors(proc.stderr)),
                   "bake", "cannot unpickle", "PYTHONPATH")
    assert not _files(out) and not _hidden(out)


def test_scheduler_needs_frames(cluster, tmp_path):
    c, _ = cluster
    proc = ruga("bake", SCENE, "--shader", "ruga_wrinkles", "--res", "8", "-o", f"height={tmp_path}/h.exr",
                "--scheduler", c.scheduler_address)
    one_line_error(proc, "bake", "--scheduler", "--frames")


def test_cluster_sweep_and_regress(cluster, tmp_path):
    """A sweep's contact sheet through the cluster is the local one, byte for byte; a regression spec passes there
    and its report is written by the head."""
    c, _ = cluster
    sheets = []
    for where, extra in (("local", []), ("cluster", ["--scheduler", c.scheduler_address])):
        out = str(tmp_path / f"{where}.png")
        proc = ruga("sweep", "plane_uniaxial_compress", "--bake", "--res", "24", "--x", "rho=0.0002,0.0005",
                    "--y", "omega=150,300", "-o", out, *extra)
        assert proc.returncode == 0, proc.stderr
        sheets.append(open(out, "rb").read())
    assert sheets[0] == sheets[1]
    spec = os.path.join(REPO, "tests", "regress", "wrinkles_plane")
    proc = ruga("regress", spec, "--out", str(tmp_path / "regress"), "--scheduler", c.scheduler_address)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert " 0 failed" in proc.stdout and os.path.exists(tmp_path / "regress" / "junit.xml")


def test_cluster_fit_is_the_local_fit(cluster, tmp_path):
    """A fit with a fixed seed through the cluster gives the local fit's parameters and every candidate's loss.
    The control report is given (--trusted; made-up scales, the same for both runs), so neither runs the control
    group: what is compared is the search and its evaluations."""
    c, _ = cluster
    report = tmp_path / "control.json"
    report.write_text(json.dumps({"threshold": 0.9, "trusted": ["psd", "lbp"], "metrics": {
        n: {"trusted": True, "same_median": 0.1, "different_median": 1.0} for n in ("psd", "lbp")}}))
    runs = {}
    for where, extra in (("local", ["--workers", "2"]), ("cluster", ["--scheduler", c.scheduler_address])):
        d = tmp_path / where
        d.mkdir()
        proc = tool("fit", SKIN, "--preset", "rubber", "--texture", "skin", "--res", "64", "--generations", "2",
                    "--popsize", "4", "--seed", "3", "--trusted", str(report), "--log", str(d / "fit.jsonl"),
                    "-o", str(d / "fitted.json"), *extra)
        assert proc.returncode == 0, proc.stderr
        with open(d / "fitted.json", encoding="utf-8") as fh:
            fitted = json.load(fh)
        with open(d / "fit.jsonl", encoding="utf-8") as fh:
            losses = sorted((e["key"], e["loss"]) for e in map(json.loads, fh) if "loss" in e)
        runs[where] = (fitted, losses)
    assert len(runs["local"][1]) >= 8
    assert runs["cluster"] == runs["local"]
