# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga fit``: fit the microstructure's parameters to exemplar height maps (CMA-ES on the trusted metrics).

Each candidate is baked (``micro_height``, UV space) on a flat patch whose texel matches the exemplars'
(``--texel-size``, metres per pixel), preprocessed like them and scored against every exemplar by the metrics the
control group trusts (``ruga control``; the exemplars join its set as one texture, ``--texture``). A metric's
value is normalised by the control group: 0 is as close as two crops of one texture (the median), 1 as far as two
different textures; an exemplar's loss is the mean over the trusted metrics, and the objective over the set is
(1 - w) mean + w worst of the exemplars' losses (``--worst-weight`` w). ``--leave-one-out`` also fits on all but
one exemplar, for each, and scores the held-out one. ``--capture SPEC`` records every candidate as the exemplars
were recorded (bit depth, JPEG; ``texstats.Capture``) before comparing, so the fit cannot win by imitating the
recording: the skin scans want ``jpeg:90``.
CMA-ES (``cma``) searches the chosen parameters in [0, 1] coordinates (log-scaled where the shader's slider
range spans decades) from ``--preset``; ``--restarts K`` runs K searches per fit and per fold (the first from the
start, the others from seeded uniform points in the box) and keeps the best objective over them. ``--finalists N``
then re-scores the fit's N best distinct candidates on other pattern seeds (``--finalist-seeds``) and keeps the best
objective over both seed sets, for the full fit and every fold alike: a search's best is partly the luck of its
seeds. Candidates are baked in batch: each worker process (``--workers``,
default all cores, or the workers of a Dask cluster with ``--scheduler``, docs/cluster.md) holds one renderer
session and bakes many candidates. Every evaluation is appended to a JSONL
log (``--log``); re-running with the same log replays the search without re-evaluating anything it holds. The
best parameters are written as a presets.json entry (``-o``). Example::

    tools/ruga fit data/skin_*.png --preset skin --capture jpeg:90 --generations 40 --leave-one-out -o fitted.json
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from typing import Any

import numpy as np

from ..site.errors import RugaError
from ..site.progress import note, track
from . import control
from .fit_objective import DEFAULT_WORST_WEIGHT, exemplar_losses, normalised
from .fit_results import choose_placement, format_tables, preset_entry, score_baselines
from .fit_setup import DEFAULT_OUTPUT, DEFAULT_SEARCH, DEFAULT_SHADER, DEFAULT_TEXEL, FitSetup, parse_seeds, setup
from .fit_workers import Log, Pool, evaluate_task
from .texstats import write_json


def _progress(msg: str) -> None:
    note("fit", msg)


def restart_start(dims: int, seed: int, restart: int) -> list[float]:
    """Restart ``restart``'s start point (restart >= 1): uniform in the [0, 1] box, drawn from (seed, restart) alone,
    so the full fit and every leave-one-out fold start their restarts at the same points."""
    return [float(x) for x in np.random.default_rng([seed, restart]).uniform(0.0, 1.0, dims)]


def pooled_values(parts: list[tuple[dict[str, dict[str, float]], int]]) -> dict[str, dict[str, float]]:
    """Metric values over the union of disjoint seed sets from each set's (values, number of seeds): the means
    weighted by the seed counts, i.e. what one :meth:`Worker.evaluate` over all the seeds averages."""
    total = sum(n for _, n in parts)
    first = parts[0][0]
    return {name: {k: float(sum(v[name][k] * n for v, n in parts) / total) for k in first[name]} for name in first}


class Search:
    """One fit's evaluations: candidates scored through the log (what it lacks evaluated in parallel through
    ``pool.imap_unordered``), the best so far and every distinct candidate the searches evaluated."""

    def __init__(self, fs: FitSetup, log: Log, pool: Any) -> None:
        self.fs, self.log, self.pool = fs, log, pool
        self.counts = {"evaluated": 0, "reused": 0}
        self.best: dict[str, Any] | None = None
        self.searched: dict[str, dict[str, Any]] = {}  # by key, in order
        self.start: dict[str, Any] = {}  # the start point's entry

    def _offer(self, entry: dict[str, Any]) -> None:
        if self.best is None or entry["loss"] < self.best["loss"]:
            self.best = entry

    def batch(self, cands: list[tuple[dict[str, Any], list[float] | None]], label: str, track: bool = True,
              on: FitSetup | None = None) -> list[dict[str, Any]]:
        """Log entries of the candidates (params, u) under setup ``on`` (default the fit's; its pattern seeds),
        evaluating those the log lacks; ``track``: candidates of the search (they may become its best)."""
        on = on or self.fs
        entries: dict[int, dict[str, Any]] = {}
        todo = {}
        for i, (p, u) in enumerate(cands):
            k = on.key(p)
            hit = self.log.get(k)
            if hit is not None:  # the log's values; the loss is this objective's (a fold trains on fewer)
                entries[i] = dict(hit, loss=on.loss(hit["values"]))
                self.counts["reused"] += 1
            elif k not in todo:
                todo[k] = (i, p, u)
        tasks = [{"config": on.config, "key": k, "params": p} for k, (i, p, u) in todo.items()]
        done = len(entries)
        for res in self.pool.imap_unordered(evaluate_task, tasks):
            i, p, u = todo[res["key"]]
            entry = {"key": res["key"], "label": label, "index": i, "u": None if u is None else [float(x) for x in u],
                     "params": p, "values": res["values"], "loss": on.loss(res["values"]),
                     "seconds": round(res["seconds"], 3)}
            self.log.add(entry)
            entries[i] = entry
            self.counts["evaluated"] += 1
            done += 1
            if track:
                self._offer(entry)
            _progress(f"{label} [{done}/{len(cands)}] loss {entry['loss']:.4f}"
                      + (f"  best {self.best['loss']:.4f}" if self.best else "") + f"  ({res['seconds']:.1f} s)")
        out = [entries.get(i) or dict(self.log.get(on.key(p)), loss=on.loss(self.log.get(on.key(p))["values"]))
               for i, (p, _) in enumerate(cands)]  # duplicates share one
        if track:
            for e in out:
                self._offer(e)
                self.searched.setdefault(e["key"], e)
        return out

    def restart(self, x: list[float], start: dict[str, Any], cma_seed: int, sigma0: float, generations: int,
                popsize: int | None, tag: str) -> tuple[dict[str, Any], int]:
        """One CMA-ES search from ``x`` (whose entry is ``start``): its best entry and the generations it ran."""
        import cma  # an evaluation dependency (requirements/eval.txt), imported when a search runs

        opts = {"bounds": [0.0, 1.0], "seed": cma_seed, "verbose": -9, "maxiter": generations}
        if popsize:
            opts["popsize"] = popsize
        es = cma.CMAEvolutionStrategy(x, sigma0, opts)
        mine, g = start, 0
        for _ in track(range(generations), "fit", "generation", lambda i: f"{tag}generation"):
            if es.stop():
                break
            us = [list(map(float, u)) for u in es.ask()]
            entries = self.batch([(self.fs.params(u), u) for u in us], f"{tag}generation {g + 1}/{generations}")
            es.tell(us, [e["loss"] for e in entries])
            g += 1
            mine = min([mine, *entries], key=lambda e: e["loss"])
            _progress(f"{tag}generation {g}/{generations}: best {self.best['loss']:.4f} (start "
                      f"{self.start['loss']:.4f}), step {es.sigma:.3g}")
        return mine, g

    def place(self, exemplar: str, finalist_seeds: list[int] | None) -> dict[str, Any]:
        """The best placed on ``exemplar`` (choose_placement on the pattern seeds), with, given finalist seeds, the
        placed parameters' loss there on those seeds (``finalist_loss``: seeds the choice did not see)."""
        def held(cands: list[dict[str, Any]], on: FitSetup = self.fs) -> list[float]:
            return [exemplar_losses(e["values"], self.fs.scales)[exemplar]
                    for e in self.batch([(p, None) for p in cands], "placement", track=False, on=on)]

        placement = choose_placement(self.best["params"], held)
        if finalist_seeds is not None:
            placement["finalist_seeds"] = list(finalist_seeds)
            placement["finalist_loss"] = held([placement["params"]], self.fs.with_seeds(placement["finalist_seeds"]))[0]
        _progress(f"placed on {exemplar}: direction turned by {placement['turn']:g} degrees, loss "
                  f"{placement['loss']:.4f} (as fitted {placement['losses']['0']:.4f})")
        return placement


def run_fit(fs: FitSetup, generations: int, popsize: int | None, sigma0: float, seed: int, log: Log,
            pool: Any, preset_params: dict[str, Any] | None = None, restarts: int = 1, finalists: int = 0,
            finalist_seeds: list[int] | None = None, place: str | None = None) -> dict[str, Any]:
    """The CMA-ES loop: ask, evaluate what the log lacks (in parallel through ``pool.imap_unordered``), tell.

    The start point (the preset, with ``--start`` applied) is evaluated first, and ``preset_params`` (the plain
    preset, when it differs from the start) beside it. With ``restarts`` > 1 the search runs that many times, each
    with the full budget (``generations``): the first from the start point with CMA-ES seed ``seed`` (the search a
    single run makes), restart r from a point drawn uniformly in the box (:func:`restart_start`) with seed
    ``seed + r``; the best is the lowest objective over all of them (a multi-start: the objective is multimodal).
    With ``finalists`` N > 0 the best is then chosen again (:func:`rescore_finalists`): the N best distinct
    candidates the searches evaluated are evaluated on ``finalist_seeds`` too, and the lowest objective over both
    seed sets wins. Returns {"best", "start", "preset": log entries, "evaluated": n new, "reused": n from the log,
    "generations": g (summed over the restarts), "restarts": [each restart's best objective], "finalists": the
    re-scoring's record or None, "placement": see below}.

    With ``place`` (an exemplar's name, a leave-one-out fold's held-out one) the best is then placed on that
    exemplar (:func:`choose_placement`, on the pattern seeds): "placement" holds the choice and, with finalist
    seeds, the placed parameters' loss there on those seeds (``finalist_loss``: seeds the choice did not see).
    """
    search = Search(fs, log, pool)
    x0 = [d.unit(fs.base[d.name]) for d in fs.dims]
    start = search.start = search.batch([(fs.params(x0), x0)], "start")[0]
    preset = None
    if preset_params is not None and fs.key(preset_params) != start["key"]:
        preset = search.batch([(preset_params, None)], "preset", track=False)[0]
    gen, bests = 0, []
    for r in range(max(1, restarts)):
        tag = f"restart {r + 1}/{restarts} " if restarts > 1 else ""
        xr = x0 if r == 0 else restart_start(len(fs.dims), seed, r)
        mine = start if r == 0 else search.batch([(fs.params(xr), xr)], f"{tag}start")[0]
        mine, g = search.restart(xr, mine, seed + r, sigma0, generations, popsize, tag)
        gen += g
        bests.append(mine["loss"])
        if restarts > 1:
            _progress(f"{tag}done: its best {mine['loss']:.4f}, overall {search.best['loss']:.4f}")
    finals = None
    if finalists > 0:
        search.best, finals = rescore_finalists(
            fs, list(search.searched.values()), finalists, list(finalist_seeds or []),
            lambda cands, setup: search.batch(cands, "finalists", track=False, on=setup))
    placement = None
    if place is not None:
        placement = search.place(place, list(finalist_seeds or []) if finalists > 0 else None)
    return {"best": search.best, "start": start, "preset": preset or start, "generations": gen, "restarts": bests,
            "finalists": finals, "placement": placement, **search.counts}


def rescore_finalists(fs: FitSetup, searched: list[dict[str, Any]], n: int, seeds: list[int],
                      evaluate: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Choose a fit's best again on more pattern seeds: the ``n`` best of the distinct candidates its searches
    evaluated (``searched``: log entries, lowest objective on the pattern seeds first; ties in evaluation order)
    are evaluated on ``seeds`` (``evaluate(cands, setup)``: run_fit's logged batch, under ``fs.with_seeds(seeds)``)
    and the one with the lowest objective over the pattern and finalist seeds together (:func:`pooled_values`) wins.

    Returns (the winner: its log entry with the pooled values and objective, ``pattern_loss``, ``finalist_loss``
    and ``seeds``; the record: the seeds, each finalist's keys, parameters and three objectives, the winner's
    index).
    """
    ranked = sorted(searched, key=lambda e: e["loss"])[:n]
    on = fs.with_seeds(seeds)
    rescored = evaluate([(e["params"], e["u"]) for e in ranked], on)
    pattern_seeds = list(fs.config["pattern_seeds"])
    rows = []
    for e, r in zip(ranked, rescored):
        values = pooled_values([(e["values"], len(pattern_seeds)), (r["values"], len(seeds))])
        rows.append({"key": e["key"], "finalist_key": r["key"], "label": e["label"], "params": e["params"],
                     "loss": e["loss"], "finalist_loss": r["loss"], "pooled_loss": fs.loss(values), "values": values})
    win = min(range(len(rows)), key=lambda i: rows[i]["pooled_loss"])
    w = rows[win]
    _progress(f"finalists on seeds {','.join(map(str, seeds))}: winner {win + 1}/{len(rows)}, objective "
              f"{w['pooled_loss']:.4f} over both seed sets ({w['loss']:.4f} on the pattern seeds, "
              f"the search's best {rows[0]['loss']:.4f} -> {rows[0]['pooled_loss']:.4f})")
    winner = dict(ranked[win], values=w["values"], loss=w["pooled_loss"], pattern_loss=w["loss"],
                  finalist_loss=w["finalist_loss"], seeds=pattern_seeds + list(seeds))
    record = {"pattern_seeds": pattern_seeds, "seeds": list(seeds), "winner": win,
              "candidates": [{k: v for k, v in r.items() if k != "values"} for r in rows]}
    return winner, record


def leave_one_out(fs: FitSetup, generations: int, popsize: int | None, sigma0: float, seed: int, log: Log,
                  pool: Any, restarts: int = 1, finalists: int = 0,
                  finalist_seeds: list[int] | None = None, place: bool = False) -> list[dict[str, Any]]:
    """For each exemplar, the same fit on all the others; the fold's best scored on the held-out exemplar (and,
    with ``place``, placed on it: :data:`PLACEMENT_TURNS`, the fold's "placement").

    Folds share the log with the full fit (an entry holds the values against every exemplar, so a candidate any
    fold already baked is reused; its loss is recomputed for the fold's training set). The held-out exemplar's
    values never enter the fold's objective (nor its finalists' choice).
    """
    folds = []
    for held, _ in fs.exemplars:
        fold = dataclasses.replace(fs, train=[n for n in fs.train if n != held])
        _progress(f"leave-one-out: fitting on {', '.join(fold.train)}; {held} held out")
        r = run_fit(fold, generations, popsize, sigma0, seed, log, pool, restarts=restarts, finalists=finalists,
                    finalist_seeds=finalist_seeds, place=held if place else None)
        best = r["best"]
        folds.append({"held_out": held, "train": fold.train, "train_loss": best["loss"],
                      "held_out_loss": exemplar_losses(best["values"], fs.scales)[held],
                      "held_out_metrics": normalised(best["values"][held], fs.scales), "params": best["params"],
                      "evaluated": r["evaluated"], "reused": r["reused"], "restarts": r["restarts"],
                      **({"finalists": r["finalists"]} if r["finalists"] else {}),
                      **({"placement": r["placement"]} if r["placement"] else {})})
    return folds


# ------------------------------------------------------------------------------------------------- CLI
def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "\n".join(__doc__.splitlines()[2:])
    p.add_argument("exemplars", nargs="+", metavar="[NAME=]EXEMPLAR",
                   help="the exemplar height maps (PNG, EXR, ...), one texture at one texel size; NAME defaults to the stem")
    p.add_argument("--texture", default=None,
                   help="the exemplars' texture name in the control group (default: the preset's name)")
    p.add_argument("--negate", action="append", default=[], metavar="NAME[,NAME]",
                   help="read these exemplars as height = 1 - grey: maps whose creases are bright (a roughness or "
                        "cavity map; the shaders' furrows are low)")
    p.add_argument("--capture", action="append", default=[], metavar="[NAME[,NAME]=]SPEC",
                   help="how the exemplars were recorded, re-enacted on every candidate before it is compared with "
                        "them: jpeg:Q (8-bit JPEG at quality Q), 8bit, 16bit or none; without NAME, every exemplar "
                        "(the skin scans: jpeg:90, data/README.md)")
    p.add_argument("--worst-weight", type=float, default=DEFAULT_WORST_WEIGHT,
                   help=f"objective = (1 - w) mean + w worst of the exemplars' losses (default {DEFAULT_WORST_WEIGHT:g})")
    p.add_argument("--leave-one-out", action="store_true",
                   help="also fit on all but one exemplar, for each, and score the held-out one (same settings and log)")
    p.add_argument("--place-held-out", action="store_true",
                   help="with --leave-one-out, also place each fold's fit on its held-out exemplar: the contrast's "
                        "direction turned by 0, 30, ... 150 degrees, the best kept (on the pattern seeds; scored on "
                        "--finalist-seeds when given), as the baselines keep their best scale")
    p.add_argument("--preset", default="skin", help="starting preset (default skin)")
    p.add_argument("--start", metavar="ENTRY.json",
                   help="start from these parameters over the preset's (`ruga analyze -o`, an earlier fit's -o)")
    p.add_argument("--shader", default=DEFAULT_SHADER, help=f"shader (default {DEFAULT_SHADER})")
    p.add_argument("--output", default=DEFAULT_OUTPUT, help=f"shader output compared (default {DEFAULT_OUTPUT})")
    p.add_argument("--texel-size", type=float, default=DEFAULT_TEXEL,
                   help=f"exemplar metres per pixel; candidates are baked at this texel (default {DEFAULT_TEXEL:g})")
    p.add_argument("--res", type=int, default=256, help="candidate bake size in pixels (default 256)")
    p.add_argument("--params", help=f"comma-separated parameters to fit (default: {','.join(DEFAULT_SEARCH)})")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI[:log|lin]",
                   help="search range of a parameter (default: the shader's slider range)")
    p.add_argument("--generations", type=int, default=30, help="CMA-ES generations (default 30)")
    p.add_argument("--popsize", type=int, default=None, help="candidates per generation (default: CMA-ES's 4+3ln(n))")
    p.add_argument("--sigma", type=float, default=0.2, help="initial step size in [0,1] coordinates (default 0.2)")
    p.add_argument("--seed", type=int, default=1, help="CMA-ES random seed (default 1)")
    p.add_argument("--restarts", type=int, default=1,
                   help="CMA-ES searches per fit (and per leave-one-out fold), each of --generations: the first from "
                        "the start, the others from points drawn uniformly in the search box (seeded by --seed); the "
                        "best objective over all of them is kept (default 1)")
    p.add_argument("--pattern-seeds", default=None,
                   help="comma-separated shader seeds to average each candidate over (default: the preset's)")
    p.add_argument("--finalists", type=int, default=0, metavar="N",
                   help="after a fit's searches (and each fold's), evaluate its N best distinct candidates on "
                        "--finalist-seeds too and keep the best objective over both seed sets (default 0: off)")
    p.add_argument("--finalist-seeds", default=None, metavar="S[,S]",
                   help="comma-separated shader seeds for --finalists, none of them a pattern seed")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="evaluate the candidates on the Dask scheduler at ADDRESS (tcp://host:8786) instead of "
                        "local worker processes; the log and the resume stay here (docs/cluster.md)")
    p.add_argument("--log", default=None, help="resumable JSONL log (default: none)")
    p.add_argument("--trusted", metavar="REPORT.json", help="use this control report instead of running the control group")
    p.add_argument("--baselines", action="store_true", help="also score fBm, Voronoi F1 and isotropic Gabor baselines")
    p.add_argument("--json", dest="json_out", metavar="FILE", help="write the fit summary as JSON")
    p.add_argument("-o", dest="out", required=True, help="fitted preset (a presets.json entry) .json")
    control.add_arguments(p, files=False, crop=False)  # the control crops are the candidates' size
    control.add_prep_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    if args.generations < 0:
        raise RugaError(f"--generations {args.generations}: expected >= 0")
    if args.popsize is not None and args.popsize < 2:
        raise RugaError(f"--popsize {args.popsize}: expected >= 2")
    if not 0 < args.sigma <= 1:
        raise RugaError(f"--sigma {args.sigma}: expected 0 < sigma <= 1")
    if args.restarts < 1:
        raise RugaError(f"--restarts {args.restarts}: expected >= 1")
    if args.workers is not None and args.workers < 1:
        raise RugaError(f"--workers {args.workers}: expected >= 1")
    if args.finalists < 0:
        raise RugaError(f"--finalists {args.finalists}: expected >= 0")
    if args.finalists and not args.finalist_seeds:
        raise RugaError(f"--finalists {args.finalists} needs --finalist-seeds")
    if args.finalist_seeds and not args.finalists:
        raise RugaError("--finalist-seeds is used only with --finalists N (N > 0)")
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        raise RugaError(f"{args.out}: cannot write: directory {out_dir} does not exist")
    fs = setup(args)
    try:
        return _fit_and_report(args, fs)
    finally:
        fs.close()


def _fit_and_report(args: argparse.Namespace, fs: FitSetup) -> int:
    log = Log(args.log)
    if log.skipped:
        _progress(f"note: {log.skipped} unreadable line(s) in {args.log} ignored")
    workers = max(1, args.workers or os.cpu_count() or 1)
    names = [n for n, _ in fs.exemplars]
    _progress(f"trusted metrics: {', '.join(fs.config['metrics'])}; fitting {', '.join(d.name for d in fs.dims)} "
              f"to {', '.join(names)}; {workers} worker(s), {fs.config['res']} px bakes at "
              f"{fs.config['texel'] * 1e3:g} mm")
    t0 = time.perf_counter()
    if args.scheduler:  # distributed is imported only for a cluster fit: a local one does not pay for it
        from ..render.cluster import DaskPool  # Dask: only with --scheduler

        pool: Any = DaskPool(args.scheduler)
    else:
        pool = Pool(workers)
    try:
        finalist_seeds = parse_seeds(args.finalist_seeds, "--finalist-seeds") if args.finalists else None
        result = run_fit(fs, args.generations, args.popsize, args.sigma, args.seed, log, pool, fs.preset_params,
                         args.restarts, args.finalists, finalist_seeds)
        folds = leave_one_out(fs, args.generations, args.popsize, args.sigma, args.seed, log, pool, args.restarts,
                              args.finalists, finalist_seeds, args.place_held_out) if args.leave_one_out else []
    finally:
        pool.close()
    wall = time.perf_counter() - t0
    best, start = result["best"], result["start"]
    what = os.path.basename(names[0]) if len(names) == 1 else f"{len(names)} exemplars ({', '.join(names)})"
    objective = "" if len(names) == 1 else f" ({1 - fs.worst_weight:g} mean + {fs.worst_weight:g} worst)"
    summary = (f"Fitted by ruga fit to {what} ({args.texel_size * 1e3:g} mm texel) from the "
               f"'{args.preset}' preset: loss{objective} {best['loss']:.4f} (preset {result['preset']['loss']:.4f}; "
               f"0 = like another crop of the exemplar, 1 = like another texture) on {', '.join(fs.config['metrics'])}. "
               + str(fs.preset.get("description", "")))
    write_json(args.out, preset_entry(fs, best, summary))
    baselines = score_baselines(fs.exemplars, fs.config, fs.scales) if args.baselines else {}
    print(format_tables(fs, result, baselines, folds, os.path.basename(args.out),
                        os.path.basename(args.start) if args.start else None, args.preset))
    print(f"{result['evaluated'] + sum(f['evaluated'] for f in folds)} evaluated, "
          f"{result['reused'] + sum(f['reused'] for f in folds)} from the log, {result['generations']} generations, "
          f"{wall:.1f} s")
    print(args.out)
    if args.json_out:
        write_json(args.json_out, {"best": best, "start": start, "preset": result["preset"], "baselines": baselines,
                                   "leave_one_out": folds, "exemplars": names, "worst_weight": fs.worst_weight,
                                   "trusted": fs.config["metrics"], "scales": fs.scales,
                                   "dims": [d.describe() for d in fs.dims], "evaluated": result["evaluated"],
                                   "reused": result["reused"], "generations": result["generations"],
                                   "restarts": result["restarts"],
                                   **({"finalists": result["finalists"]} if result["finalists"] else {}),
                                   "seconds": wall})
    return 0


