# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga regress``: regression renders for a studio's CI, and the comparison core of the project's own tests.

A render spec is a folder holding ``test.toml``::

    description = "what the images show"
    shader = "ruga_wrinkles"          # default shader of [[bake]] entries (a built name or a .oso path)
    [[bake]]                           # one `ruga bake` run, exactly as a user would type it
    name = "plane"                     # its images are "<name>.<output>"
    scene = "plane_30.usda"            # relative to the spec folder, or a name from scenes/
    res = [96, 96]
    frame = 1                          # optional
    params = { rho = 0.4 }             # optional --param values
    args = ["--preset", "skin"]        # optional extra arguments
    outputs = ["height", "tension"]
    [[render]]                         # one `ruga render` run through the scene camera
    name = "cam"
    scene = "elbow"
    beauty = true                      # or: output = "tension" (a data render)
    res = [96, 72]
    spp = 8
    [[compare]]                        # the image against its reference, by OpenImageIO's idiff
    image = "cam.beauty"
    ref = "ref/beauty.exr"
    failthresh = 0.02                  # a pixel fails when any channel differs by more than this
    failpercent = 1.0                  # ... and the comparison fails when more than this % of pixels fail
    hardfail = 0.5                     # ... or when any pixel differs by more than this

An entry with ``each = [{case = "a", x = 1}, ...]`` stands for one entry per item, ``{key}`` in its strings
filled from the item (a string that is exactly ``"{key}"`` takes the value with its type). A comparison passes
when its image matches ``ref`` or an accepted variant ``ref/NAME*.EXT`` beside it (a renderer update that
legitimately changes pixels adds a variant instead of rewriting the reference, as OSL's testsuite accepts
``ref/out*.exr``).

``ruga regress DIR...`` runs every spec under the folders given and writes, into ``--out``, each spec's
images, a JUnit XML report (``junit.xml``: one test case per comparison, an error case per spec that could
not render) and an HTML page of the failures (``report.html``: result, reference and difference side by
side). It exits 1 when anything failed. ``--update`` (or ``RUGA_UPDATE_REFS=1``) rewrites the references of
failing or missing comparisons only; ``--thresh-scale`` (or ``RUGA_TEST_THRESH_SCALE``) scales every
threshold, for odd platforms, as OSL's testsuite does.
"""

from __future__ import annotations

import argparse
import glob
import html
import os
import shutil
import subprocess
import time
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from ..io.atomic import atomic_output
from ..io.exr import read_exr, write_exr
from ..render.bake import check_output_dir, frame_path
from ..render.commands import run_ruga
from ..site.errors import RugaError
from ..site.paths import REPO_ROOT, RUGA_COMMAND, build_dir, oiio_tool
from ..site.progress import note, track

#: the ``tools/ruga`` command every entry runs, as a user would
RUGA = RUGA_COMMAND


@dataclass
class Case:
    """One comparison (or one spec that failed before comparing): a JUnit test case."""

    spec: str
    name: str
    seconds: float = 0.0
    failure: str | None = None  # the comparison failed: why
    error: str | None = None  # the spec could not run: why (its log)
    previews: dict[str, str] = field(default_factory=dict)  # "new"/"ref"/"diff" -> PNG path, on failure

    @property
    def ok(self) -> bool:
        return self.failure is None and self.error is None


@dataclass
class Context:
    """One spec's run: its folder, where its images go, and the images made so far."""

    name: str
    dir: str
    out_dir: str
    spec: dict[str, Any]
    shader: str
    images: dict[str, np.ndarray] = field(default_factory=dict)
    logs: dict[str, str] = field(default_factory=dict)
    backend: str = "cycles"
    repo: str = REPO_ROOT  # the checkout
    ruga: str = RUGA  # the tools/ruga command

    def _scene(self, scene: str) -> str:
        local = os.path.join(self.dir, scene)
        return local if os.path.exists(local) else scene

    def _run(self, name: str, cmd: list[str], expect_fail: bool = False) -> subprocess.CompletedProcess:
        """Run a command line: ``tools/ruga``'s through commands.run_ruga (a bake in the kept process), any other
        on its own."""
        if cmd[0] == RUGA:
            proc = run_ruga(cmd[1:])
        else:
            proc = subprocess.run(cmd, capture_output=True, text=True)
        self.logs[name] = " ".join(cmd) + "\n" + proc.stdout + proc.stderr
        if proc.returncode != 0 and not expect_fail:
            raise AssertionError(f"'{name}' failed ({proc.returncode}):\n{self.logs[name]}")
        return proc

    def bake(self, name: str, scene: str, outputs: list[str], res: list[int] | None = None,
             params: dict[str, Any] | None = None, frame: float | None = None, args: list[str] | None = None,
             shader: str | None = None, expect_fail: bool = False, **_: Any) -> subprocess.CompletedProcess:
        """Run ``ruga bake`` and load its outputs into :attr:`images` as ``<name>.<output>``."""
        cmd = [RUGA, "bake", self._scene(scene), "--shader", shader or self.shader, "--res", *map(str, res or [64])]
        cmd += _common_args(frame, params, args)
        paths = {o: os.path.join(self.out_dir, f"{name}.{o}.exr") for o in outputs}
        for o, p in paths.items():
            cmd += ["-o", f"{o}={p}"]
        proc = self._run(name, cmd, expect_fail)
        if proc.returncode == 0:
            for o, p in paths.items():
                self.images[f"{name}.{o}"] = read_exr(p)
        return proc

    def bake_frames(self, prefix: str, scene: str, outputs: list[str], frames: list[float],
                    res: list[int] | None = None, params: dict[str, Any] | None = None,
                    shader: str | None = None) -> subprocess.CompletedProcess:
        """One ``ruga bake --frames`` (one renderer session for every frame) into :attr:`images` as
        ``<prefix><frame>.<output>``: what :meth:`bake` per frame gives, at the cost of one scene load."""
        cmd = [RUGA, "bake", self._scene(scene), "--shader", shader or self.shader, "--res", *map(str, res or [64]),
               "--frames", ",".join(f"{f:g}" for f in frames)]
        cmd += _common_args(None, params, None)
        patterns = {o: os.path.join(self.out_dir, f"{prefix}####.{o}.exr") for o in outputs}
        for o, p in patterns.items():
            cmd += ["-o", f"{o}={p}"]
        proc = self._run(prefix + "frames", cmd + ["--force"])
        for f in frames:
            for o, p in patterns.items():
                self.images[f"{prefix}{f:g}.{o}"] = read_exr(frame_path(p, f))
        return proc

    def render(self, name: str, scene: str, output: str, res: list[int], spp: int = 1,
               params: dict[str, Any] | None = None, frame: float | None = None,
               args: list[str] | None = None) -> np.ndarray:
        """Run ``ruga render`` through the scene camera; store ``<name>.<output>`` (``beauty``: the lit
        material, a PNG with its linear EXR beside it)."""
        path = os.path.join(self.out_dir, f"{name}.{output}.exr")
        cmd = [RUGA, "render", self._scene(scene), "--res", *map(str, res), "--spp", str(spp)]
        if output == "beauty":
            cmd += ["--beauty", "-o", path[:-4] + ".png"]
        else:
            cmd += ["--shader", self.shader, "--output", output, "-o", path]
        self._run(name, cmd + _common_args(frame, params, args))
        self.images[f"{name}.{output}"] = read_exr(path)
        return self.images[f"{name}.{output}"]


def _common_args(frame: float | None, params: dict[str, Any] | None, args: list[str] | None) -> list[str]:
    """``--frame``, one ``--param k=v`` per parameter (lists as space-separated components), extra arguments."""
    cmd = ["--frame", str(frame)] if frame is not None else []
    for k, v in (params or {}).items():
        v = " ".join(map(str, v)) if isinstance(v, (list, tuple)) else v
        cmd += ["--param", f"{k}={v}"]
    return cmd + list(args or [])


def expand(entries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Entries with ``each = [...]`` as one entry per item, ``{key}`` placeholders filled."""
    def fill(value: Any, item: dict[str, Any]) -> Any:
        if isinstance(value, str):
            for key, v in item.items():
                if value == "{" + key + "}":
                    return v
            try:
                return value.format(**item)
            except (KeyError, IndexError, ValueError):
                return value
        if isinstance(value, list):
            return [fill(v, item) for v in value]
        if isinstance(value, dict):
            return {k: fill(v, item) for k, v in value.items()}
        return value

    out = []
    for entry in entries:
        items = entry.get("each")
        if items is None:
            out.append(entry)
            continue
        if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
            raise RugaError(f"entry {entry.get('name', '?')}: 'each' must be a list of tables")
        body = {k: v for k, v in entry.items() if k != "each"}
        out += [fill(body, item) for item in items]
    return out


def load_spec(spec_dir: str) -> dict[str, Any]:
    """A spec folder's ``test.toml``, its loops expanded; a missing or malformed file is a RugaError."""
    path = os.path.join(spec_dir, "test.toml")
    try:
        with open(path, "rb") as fh:
            spec = tomllib.load(fh)
    except FileNotFoundError:
        raise RugaError(f"{spec_dir}: no test.toml (a render spec is a folder holding test.toml)") from None
    except tomllib.TOMLDecodeError as exc:
        raise RugaError(f"{path}: not valid TOML: {exc}") from None
    for kind in ("bake", "render", "compare"):
        if kind in spec:
            spec[kind] = expand(spec[kind])
    for entry in spec.get("compare", []):
        if "image" not in entry or "ref" not in entry:
            raise RugaError(f"{path}: every [[compare]] needs 'image' and 'ref'")
    return spec


def run_entries(ctx: Context, backends: tuple[str, ...] = ("cycles",)) -> None:
    """Run the spec's [[bake]] and [[render]] entries (those for ``ctx.backend``)."""
    for entry in ctx.spec.get("bake", []):
        if ctx.backend in entry.get("backends", backends):
            ctx.bake(entry["name"], entry["scene"], entry["outputs"], entry.get("res"), entry.get("params"),
                     entry.get("frame"), entry.get("args"), entry.get("shader"))
    for entry in ctx.spec.get("render", []):
        ctx.render(entry["name"], entry["scene"], "beauty" if entry.get("beauty") else entry["output"],
                   entry.get("res", [64, 64]), entry.get("spp", 1), entry.get("params"), entry.get("frame"),
                   entry.get("args"))


def compare(ctx: Context, entry: dict[str, Any], scale: float = 1.0, update: bool = False) -> Case:
    """idiff of one image against its reference (or an accepted variant), with the entry's thresholds."""
    t0 = time.time()
    name = entry["image"]
    case = Case(ctx.name, name)
    if name not in ctx.images:
        case.error = f"{name}: no such image (made: {', '.join(sorted(ctx.images)) or 'none'})"
        return case
    img = ctx.images[name]
    ref_path = os.path.join(ctx.dir, entry["ref"])
    th = (float(entry.get("failthresh", 1e-6)) * scale, float(entry.get("failpercent", 0.0)) * scale,
          float(entry.get("hardfail", 3.0e38)) * scale)
    new_path = os.path.join(ctx.out_dir, name + ".new.exr")
    write_exr(new_path, img)
    vdiff = os.path.join(ctx.out_dir, name + ".vdiff.exr")
    if not os.path.exists(ref_path):
        case.failure = f"{name}: reference {entry['ref']} is missing (--update creates it)"
    elif not any(read_exr(v).shape == img.shape and _idiff(new_path, v, th, vdiff)[0]
                 for v in _variants(ref_path)[1:]):
        case.failure = _against(ctx, name, img, entry["ref"], ref_path, new_path, th, case)
    if case.failure and update:
        verb = "updated" if os.path.exists(ref_path) else "created"
        os.makedirs(os.path.dirname(ref_path), exist_ok=True)
        shutil.copyfile(new_path, ref_path)
        print(f"  {verb} reference {ref_path}")
        case.failure, case.previews = None, {}
    case.seconds = time.time() - t0
    return case


def _against(ctx: Context, name: str, img: np.ndarray, ref_rel: str, ref_path: str, new_path: str,
             th: tuple[float, float, float], case: Case) -> str | None:
    """The comparison with the main reference: None when it passes, else why (and the previews made)."""
    ref = read_exr(ref_path)
    if ref.shape != img.shape:
        return f"{name}: size/channels {img.shape} differ from {ref_rel} {ref.shape}"
    diff = os.path.join(ctx.out_dir, name + ".diff.exr")
    ok, detail = _idiff(new_path, ref_path, th, diff)
    if ok:
        return None
    peak = float(np.abs(np.nan_to_num(img)).max()) or 1.0
    for src, tag, k in ((new_path, "new", 1 / peak), (ref_path, "ref", 1 / peak), (diff, "diff", 10 / peak)):
        case.previews[tag] = os.path.join(ctx.out_dir, f"{name}.{tag}.png")
        _preview(src, case.previews[tag], k)
    return (f"{name} vs {ref_rel}: idiff failthresh {th[0]:g}, failpercent {th[1]:g}, hardfail {th[2]:g}: "
            f"{detail}")


def _variants(ref_path: str) -> list[str]:
    """The reference and its accepted variants ``NAME*.EXT`` in the same folder (the reference first)."""
    stem, ext = os.path.splitext(ref_path)
    others = sorted(p for p in glob.glob(glob.escape(stem) + "*" + ext) if p != ref_path)
    return [ref_path] + others


def _idiff(new: str, ref: str, th: tuple[float, float, float], diff: str) -> tuple[bool, str]:
    """OpenImageIO's idiff with (failthresh, failpercent, hardfail): (passed, the lines that say why not)."""
    proc = subprocess.run([oiio_tool("idiff"), "-fail", repr(th[0]), "-failpercent", repr(th[1]),
                           "-hardfail", repr(th[2]), "-o", diff, "-abs", new, ref], capture_output=True, text=True)
    detail = " ".join(ln.strip() for ln in proc.stdout.splitlines() if "error" in ln or "over" in ln)
    return proc.returncode == 0, detail


def _preview(src: str, dst: str, scale: float = 1.0) -> None:
    """An 8-bit sRGB PNG of an image for the report, scaled by ``scale``."""
    subprocess.run([oiio_tool("oiiotool"), src, "--mulc", repr(scale), "--colorconvert", "linear", "sRGB",
                    "-d", "uint8", "-o", dst], capture_output=True)


def write_html(path: str, cases: list[Case], title: str) -> str:
    """An HTML page of the failed cases: result, reference and difference (x10) side by side, image paths
    relative to the page."""
    rows = []
    for c in cases:
        if c.ok:
            continue
        head = f"<h3>{html.escape(c.spec)}: {html.escape(c.name)}</h3>"
        if c.error:
            rows.append(head + f"<pre>{html.escape(c.error)}</pre>")
            continue
        cells = "".join(f'<td><img src="{html.escape(os.path.relpath(p, os.path.dirname(path)))}" width="256">'
                        f"<br>{t}</td>" for t, p in c.previews.items())
        rows.append(head + f"<p>{html.escape(c.failure or '')}</p><table><tr>{cells}</tr></table>")
    failed = sum(not c.ok for c in cases)
    body = (f"<html><head><meta charset='utf-8'><title>{html.escape(title)}: regression failures</title></head>"
            f"<body style='background:#222;color:#ddd;font-family:sans-serif'><h1>{html.escape(title)}</h1>"
            f"<p>{len(cases) - failed} passed, {failed} failed</p>" + "".join(rows) + "</body></html>")
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(body)
    return path


def write_junit(path: str, cases: list[Case], suite: str = "ruga regress") -> str:
    """A JUnit XML report (the schema Jenkins, GitLab and GitHub read): one ``testsuite`` per spec, one
    ``testcase`` per comparison with a ``failure`` (the comparison failed) or an ``error`` (the spec could not
    render) child."""
    root = ET.Element("testsuites", name=suite, tests=str(len(cases)),
                      failures=str(sum(c.failure is not None for c in cases)),
                      errors=str(sum(c.error is not None for c in cases)),
                      time=f"{sum(c.seconds for c in cases):.3f}")
    for spec in dict.fromkeys(c.spec for c in cases):
        mine = [c for c in cases if c.spec == spec]
        ts = ET.SubElement(root, "testsuite", name=spec, tests=str(len(mine)),
                           failures=str(sum(c.failure is not None for c in mine)),
                           errors=str(sum(c.error is not None for c in mine)), skipped="0",
                           time=f"{sum(c.seconds for c in mine):.3f}")
        for c in mine:
            tc = ET.SubElement(ts, "testcase", classname=f"regress.{spec}", name=c.name, time=f"{c.seconds:.3f}")
            if c.failure is not None:
                ET.SubElement(tc, "failure", message=c.failure.splitlines()[0], type="idiff").text = c.failure
            elif c.error is not None:
                ET.SubElement(tc, "error", message=c.error.splitlines()[0], type="render").text = c.error
    ET.indent(root)
    with atomic_output(path) as tmp:
        ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def run_spec(spec_dir: str, spec: dict[str, Any], out_root: str, scale: float = 1.0,
             update: bool = False) -> list[Case]:
    """Render one loaded spec into ``out_root/<name>/`` and compare its images: one Case per comparison (one
    error Case when it could not render)."""
    spec_dir = os.path.abspath(spec_dir)
    name = os.path.basename(spec_dir)
    out_dir = os.path.join(out_root, name)
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    t0 = time.time()
    ctx = Context(name, spec_dir, out_dir, spec, spec.get("shader", "ruga_wrinkles"))
    try:
        run_entries(ctx)
    except (AssertionError, RugaError) as exc:
        return [Case(name, "render", time.time() - t0, error=str(exc))]
    cases = [compare(ctx, entry, scale, update) for entry in spec.get("compare", [])]
    if cases:
        cases[0].seconds += time.time() - t0 - sum(c.seconds for c in cases)  # the renders, on the first case
    return cases


def find_specs(paths: list[str]) -> list[str]:
    """The spec folders named, or found one level below each folder named (sorted)."""
    specs = []
    for p in paths:
        if os.path.isfile(os.path.join(p, "test.toml")):
            specs.append(p)
        elif os.path.isdir(p):
            found = sorted(os.path.dirname(t) for t in glob.glob(os.path.join(glob.escape(p), "*", "test.toml")))
            if not found:
                raise RugaError(f"{p}: no render specs (no test.toml in it or its sub-folders)")
            specs += found
        else:
            raise RugaError(f"{p}: no such folder")
    return specs


def regress_task(task: dict[str, Any]) -> tuple[dict[str, Any], list[Case]]:
    """One spec (run_spec's arguments) in any process: a cluster worker renders and compares it, the head writes
    the reports."""
    return task, run_spec(**task)


def _results(tasks: list[dict[str, Any]], scheduler: str | None) -> Iterator[tuple[dict[str, Any], list[Case]]]:
    """Each spec's cases, here in order, or from ``scheduler``'s cluster as they finish."""
    if not scheduler:
        yield from map(regress_task, tasks)
        return
    # distributed is imported here, not at the top: a local run does not pay for starting it
    from ..render.cluster import DaskPool  # Dask: only with --scheduler

    with DaskPool(scheduler) as pool:
        yield from pool.imap_unordered(regress_task, tasks)


def build_parser(p: argparse.ArgumentParser) -> None:
    p.description = ("Run folders of render specs (test.toml: [[bake]]/[[render]] entries and [[compare]] "
                     "thresholds) against their reference images; write a JUnit XML report and an HTML page of "
                     "the failures. Exit 1 when a comparison fails.")
    p.add_argument("specs", nargs="+", metavar="DIR", help="a spec folder (holding test.toml), or a folder of them")
    p.add_argument("--out", default=None, help="where images and reports go (default: <build>/regress)")
    p.add_argument("--junit", default=None, help="JUnit XML report path (default: <out>/junit.xml)")
    p.add_argument("--html", default=None, help="HTML failure page path (default: <out>/report.html)")
    p.add_argument("--update", action="store_true",
                   help="rewrite the references of failing or missing comparisons (also RUGA_UPDATE_REFS=1)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="render and compare the specs on the Dask scheduler at ADDRESS (tcp://host:8786), one "
                        "spec per task; the reports are written here (docs/cluster.md)")
    p.add_argument("--thresh-scale", type=float, default=None,
                   help="scale every threshold (default: $RUGA_TEST_THRESH_SCALE or 1)")


def run(args: argparse.Namespace) -> int:
    specs = [(d, load_spec(d)) for d in find_specs(args.specs)]  # every spec read before anything renders
    for flag, path in (("--junit", args.junit), ("--html", args.html)):
        if path:
            check_output_dir(path, flag)
    out = os.path.abspath(args.out or os.path.join(build_dir(), "regress"))
    os.makedirs(out, exist_ok=True)
    scale = args.thresh_scale or float(os.environ.get("RUGA_TEST_THRESH_SCALE", "1"))
    update = args.update or os.environ.get("RUGA_UPDATE_REFS") == "1"
    tasks = [{"spec_dir": d, "spec": spec, "out_root": out, "scale": scale, "update": update} for d, spec in specs]
    by_spec: dict[str, list[Case]] = {}
    for task, mine in track(_results(tasks, args.scheduler), "regress", "spec",
                            lambda r: os.path.basename(r[0]["spec_dir"]), total=len(tasks)):
        by_spec[task["spec_dir"]] = mine
        for c in mine:
            note("regress", f"{'ok  ' if c.ok else 'FAIL'} {c.spec}: {c.name}" + ("" if c.ok else f": {c.failure or c.error}"))
    cases = [c for d, _ in specs for c in by_spec[d]]  # the report in the specs' order, wherever they ran
    junit = write_junit(args.junit or os.path.join(out, "junit.xml"), cases)
    failed = sum(not c.ok for c in cases)
    print(f"{len(cases) - failed} passed, {failed} failed; junit: {junit}")
    if failed:
        print(f"report: {write_html(args.html or os.path.join(out, 'report.html'), cases, 'ruga regress')}")
    return 1 if failed else 0
