# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Where the fit's candidates meet the exemplars: the exemplars' features (:class:`References`), the workers that
bake and score candidates (one renderer session each, in local processes or on a Dask cluster), and the
resumable evaluation log.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import time
from typing import Any, Iterable

import numpy as np

from ..author.scene import grid_plane
from ..contract.interface import ShaderInterface
from ..io.usdmesh import StageData
from ..render.harness import Session
from ..render.process import run_task
from ..site.errors import RugaError
from .control import load_exemplar
from .texstats import Capture, Prep, compare_features, features_of, select_metrics


def patch_stage(res: int, texel: float) -> Any:
    """A flat square patch of side ``res * texel`` metres centred at the origin (rest = deformed pose), in memory."""
    mesh = grid_plane(res * texel, res * texel, 4)
    mesh.points = mesh.rest
    return StageData(path=f"<patch {res * texel:g} m>", meshes=[mesh.meshdata()], meters_per_unit=1.0, start=1.0,
                     end=1.0, camera=None)


class References:
    """The exemplars' features as a configuration describes them (preprocessing, metrics, ``negate``, ``capture``),
    and the metric values of a synthetic height map against each: the one place a candidate meets the exemplars
    (the fit's workers, the baselines, the tests' scoring).

    An exemplar with a capture (``config["capture"][name]``: :class:`texstats.Capture`'s fields) is compared with
    the candidate as that recording would have stored it, at the exemplar's own band depth; exemplars without one
    share the candidate's plain features."""

    def __init__(self, config: dict[str, Any]) -> None:
        self.prep = Prep(**config["prep"])
        self.metrics = select_metrics(config["metrics"])
        negate = config.get("negate", [])
        self.features: dict[str, Any] = {}
        self.captures: dict[str, tuple[Any, float]] = {}
        for name, path in config["exemplars"]:
            grey = load_exemplar(path, name in negate)
            self.features[name] = features_of(self.prep.apply(grey, path), self.metrics)
            spec = config.get("capture", {}).get(name)
            if spec:
                cap = Capture(**spec)
                self.captures[name] = (cap, cap.band(grey))

    @property
    def names(self) -> list[str]:
        return list(self.features)

    def compare(self, img: np.ndarray, label: str) -> dict[str, dict[str, float]]:
        """{exemplar: {metric: value}} of one raw synthetic height map."""
        plain = None
        out = {}
        for name, ref in self.features.items():
            if name in self.captures:
                cap, band = self.captures[name]
                x = self.prep.apply(cap.apply(img, band, label), label)
                feats = features_of(x, self.metrics)
            else:
                if plain is None:
                    plain = features_of(self.prep.apply(img, label), self.metrics)
                feats = plain
            out[name] = compare_features(ref, feats, self.metrics)
        return out


class Worker:
    """One renderer session (import bpy, the patch, the shader) and the exemplar's features: bakes and scores
    any number of candidates. Built lazily once per process by :func:`evaluate_task`."""

    def __init__(self, config: dict[str, Any]) -> None:
        self.config = config
        if not os.path.isfile(config["shader"]) or file_digest(config["shader"]) != config["shader_sha"]:
            raise RugaError(f"{config['shader']}: not the shader this fit was set up with (missing or rebuilt)")
        self.iface = ShaderInterface.load(config["shader"])
        self.refs = References(config)
        self.session = Session(threads=config["threads"])
        self.session.load_stage(patch_stage(config["res"], config["texel"]))

    def bake(self, params: dict[str, Any]) -> np.ndarray:
        coerced = {k: self.iface.coerce(k, v) for k, v in params.items()}
        self.session.set_shader(self.iface, coerced)
        n = self.config["res"]
        return self.session.bake(self.config["output"], n, n)[..., 0].astype(np.float64)

    def evaluate(self, params: dict[str, Any], seeds: list[int | None] | None = None) -> dict[str, dict[str, float]]:
        """Metric values against each exemplar ({exemplar: {metric: value}}), averaged over the pattern seeds
        (``seeds``, default the configuration's): one bake per seed, scored against every exemplar."""
        runs: dict[str, list[dict[str, float]]] = {name: [] for name in self.refs.names}
        for s in (self.config["pattern_seeds"] if seeds is None else seeds):
            img = self.bake(dict(params, seed=s) if s is not None else params)
            for name, values in self.refs.compare(img, "candidate").items():
                runs[name].append(values)
        return {name: {k: float(np.mean([r[k] for r in rs])) for k in rs[0]} for name, rs in runs.items()}


def _session_config(config: dict[str, Any]) -> dict[str, Any]:
    """What a :class:`Worker`'s session and references depend on: the configuration less its pattern seeds."""
    return {k: v for k, v in config.items() if k != "pattern_seeds"}


def evaluate_task(task: dict[str, Any]) -> dict[str, Any]:
    """Evaluate one candidate: ``{"config", "key", "params"}`` -> ``{"key", "values", "seconds"}``, on the
    configuration's pattern seeds.

    A plain function of picklable data with a per-process cached :class:`Worker`, so any process pool runs it:
    multiprocessing (``ruga fit --workers``) or a Dask cluster (``--scheduler``, rugakit.render.cluster, one task at a
    time per process, process.run_task). Configurations that differ only in their pattern seeds (a fit's and its
    finalists') share one worker.
    """
    t0 = time.perf_counter()
    config = task["config"]
    setup = json.dumps(_session_config(config), sort_keys=True, default=str)
    values = run_task("fit", setup, lambda: Worker(config),
                      lambda worker: worker.evaluate(task["params"], config["pattern_seeds"]))
    return {"key": task["key"], "values": values, "seconds": time.perf_counter() - t0}


class Pool:
    """``imap_unordered`` over local worker processes (spawned: bpy is not fork-safe), or in this process."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool = None

    def imap_unordered(self, func: Any, tasks: list[Any]) -> Iterable[Any]:
        if not tasks:
            return iter(())
        if self.workers <= 1:
            return map(func, tasks)
        if self._pool is None:  # started on first use: a fully logged (resumed) fit starts no renderer

            self._pool = multiprocessing.get_context("spawn").Pool(self.workers)
        return self._pool.imap_unordered(func, tasks)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


def digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


def file_digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:16]


class Log:
    """The resumable evaluation log: one JSON object per line, one line per evaluated candidate.

    A line's ``key`` hashes the configuration (exemplar, shader binary, resolution, texel, preprocessing,
    trusted metrics and their control scales, pattern seeds) and the candidate's parameters; lines of other
    configurations are kept but never matched. A torn last line (an interrupted write) is ignored.
    """

    def __init__(self, path: str | None) -> None:
        self.path = path
        self.entries: dict[str, dict[str, Any]] = {}
        self.skipped = 0
        if path and os.path.exists(path):
            with open(path, encoding="utf-8") as fh:
                for line in fh:
                    try:
                        e = json.loads(line)
                        self.entries[e["key"]] = e
                    except (json.JSONDecodeError, KeyError, TypeError):
                        self.skipped += 1
        if path:
            d = os.path.dirname(os.path.abspath(path))
            if not os.path.isdir(d):
                raise RugaError(f"{path}: cannot write: directory {d} does not exist")

    def get(self, key: str) -> dict[str, Any] | None:
        return self.entries.get(key)

    def add(self, entry: dict[str, Any]) -> None:
        self.entries[entry["key"]] = entry
        if self.path:
            line = json.dumps(entry, sort_keys=True) + "\n"
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
            try:
                os.write(fd, line.encode())  # one write of a whole line: appends do not interleave
                os.fsync(fd)
            finally:
                os.close(fd)
