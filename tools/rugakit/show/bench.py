# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga bench``: what Ruga costs in a renderer, against the shaders a user would pick instead.

Renders fixed scenes on Cycles' CPU path and reports the cost per shading sample of each setup, minus a
constant-colour baseline of the same backend (OSL or SVM), all measured in one run and repeated (min and
median), because these machines are noisy. A benchmark, not a test: ``tests/tools/test_bench.py`` only checks
that ``bench --quick`` runs and writes valid JSON.

- shading cost: a compressed plane filling a 1024^2 frame at 16 spp (``--quick``: 256^2, 4 spp), and the
  elbow, for ruga_wrinkles, ruga_microstructure and the full network, against Blender's Gabor Texture (3D,
  SVM), OSL's bare noise("gabor") with the same impulses, Blender's Voronoi F1, Noise fBm (4 octaves) and a bare
  Worley f0..f3 with Ruga's search; ruga_wrinklemaps with four bump-slopes maps against a plain blend of the same
  four maps by constant weights (the same two lookups per map, bench_shaders/texture_blend4.osl);
- detail by shading vs by geometry: the wrinkled elbow with bump + b2r on the base mesh against the same height
  as true displacement on an adaptively subdivided mesh (1 px dicing): peak memory, time, image difference;
- the harness: process start + first render (JIT), warm bake throughput; cost growth with impulses,
  octaves and resolution.

``--json FILE`` writes the record, including a ``ratios`` object (wrinkles_vs_osl_gabor, wrinkles_vs_blender_gabor,
microstructure_vs_blender_gabor, network_vs_blender_gabor, wrinklemaps4_vs_texture_blend4, displacement_memory_ratio,
displacement_time_ratio);
``--png FILE`` a bar chart.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable

import numpy as np

from ..author.b2r import make_moments
from ..author.scenes import ELBOW_VIEWS, FACE_VIEWS
from ..contract.interface import ShaderInterface
from ..contract.presets import preset_values
from ..contract.wiring import link_layers
from ..io.atomic import atomic_output
from ..io.exr import write_exr
from ..io.sheet import save_image
from ..io.usdmesh import read_stage
from ..render.harness import Session
from ..render.oslc import compile_shader
from ..render.scriptnode import script_node
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.fdio import silenced
from ..site.paths import INCLUDE_DIR, RUGA_COMMAND, SCENES_DIR, build_dir
from .demo import FACE

HERE = os.path.dirname(os.path.abspath(__file__))
PLANE = os.path.join(SCENES_DIR, "plane_uniaxial_compress.usda")
ELBOW = os.path.join(SCENES_DIR, "elbow.usda")
#: ruga_wrinkles with the fold morphology on: the physical skin_elbow preset (response_model physical, crest
#: length 1.25, crease 0.12, bandwidth 0.3)
FOLDS_PRESET = "skin_elbow"


def _log(msg: str) -> None:
    print(f"ruga bench: {msg}", file=sys.stderr, flush=True)


def _compile_probes(out: str) -> dict[str, str]:
    os.makedirs(out, exist_ok=True)
    probes = {}
    for name in ("osl_gabor", "worley4", "constant", "texture_blend4"):
        oso = os.path.join(out, name + ".oso")
        with open(os.devnull, "w") as quiet:
            if compile_shader(os.path.join(HERE, "bench_shaders", name + ".osl"), oso, [INCLUDE_DIR], stream=quiet):
                raise RugaError(f"cannot compile the benchmark probe {name}.osl")
        probes[name] = oso
    return probes


def _bench_maps(out: str) -> list[str]:
    """Four bump-slopes wrinkle maps (tools/ruga b2r of sinusoidal folds, 1024^2) for the wrinklemaps setups."""
    os.makedirs(out, exist_ok=True)
    paths = []
    n = 1024
    s, t = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    for i, angle in enumerate((0.0, 90.0, 30.0, 120.0)):
        path = os.path.join(out, f"map{i + 1}.tx")
        if not os.path.isfile(path):
            a = np.radians(angle)
            h = 1e-4 * np.sin(2 * np.pi * 24 * (s * np.cos(a) + t * np.sin(a)))
            exr = os.path.join(out, f"map{i + 1}.exr")
            write_exr(exr, h[..., None].astype(np.float32))
            make_moments(exr, path)
        paths.append(path)
    return paths


class Bench:
    """One Cycles session; each setup is a material whose Emission is driven by the pattern under test."""

    def __init__(self, res: int, spp: int, repeats: int, threads: int, clock: str = "wall") -> None:
        self.res, self.spp, self.repeats = res, spp, repeats
        #: "wall": elapsed time; "cpu": this process's CPU time (Cycles renders on threads of this process), which
        #: on a machine shared with other jobs counts only the cycles the render got, not the time it waited
        self.clock = time.process_time if clock == "cpu" else time.perf_counter
        self.session = Session(threads=threads)
        self.iface = {n: ShaderInterface.load(n) for n in ("ruga_wrinkles", "ruga_microstructure", "ruga_wrinklemaps")}
        self.probes = _compile_probes(os.path.join(build_dir(), "bench"))
        self.maps = _bench_maps(os.path.join(build_dir(), "bench", "maps"))
        self.ShaderInterface = ShaderInterface

    # ------------------------------------------------------------------------------------------ scenes
    def use_scene(self, path: str, frame: float | None, view: str) -> None:
        s = self.session
        s.load_stage(read_stage(path, frame))
        if view == "plane":  # looking straight down; 0.06 m of the 0.07 x 0.1 m compressed plane: filled
            s.look_at((0.0, 0.0, 0.1), (0.0, 0.0, 0.0), self.res, self.res, lens=60.0)
        elif view == "face":  # the face's eye_corner view (forehead and eye corner)
            s.look_at(FACE_VIEWS[0].eye, FACE_VIEWS[0].target, self.res, self.res, lens=FACE_VIEWS[0].lens)
        else:  # the elbow's inside view
            s.look_at(ELBOW_VIEWS[0].eye, ELBOW_VIEWS[0].target, self.res, self.res)

    # --------------------------------------------------------------------------------------- materials
    def _material(self, build: Callable[[Any, Any], Any]) -> None:
        """A fresh material: build(node_tree, emission) wires the Emission's Color; assigned to every mesh."""
        bpy = self.session.bpy
        mat = bpy.data.materials.new("bench")
        mat.use_nodes = True
        nt = mat.node_tree
        nt.nodes.clear()
        em = nt.nodes.new("ShaderNodeEmission")
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
        build(nt, em)
        for ob in self.session.objects:
            ob.data.materials.clear()
            ob.data.materials.append(mat)

    def _script(self, nt: Any, path: str, params: dict[str, Any] | None = None) -> Any:
        return script_node(nt, path, params)

    def setups(self) -> dict[str, tuple[str, Callable[[Any, Any], None]]]:
        """name -> (backend, builder)."""
        W, M = self.iface["ruga_wrinkles"].path, self.iface["ruga_microstructure"].path

        def constant_svm(nt, em):
            em.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1)

        def constant_osl(nt, em):
            nt.links.new(self._script(nt, self.probes["constant"]).outputs["value"], em.inputs["Color"])

        def single(path, output, params=None):
            def build(nt, em):
                nt.links.new(self._script(nt, path, params).outputs[output], em.inputs["Color"])
            return build

        folds = preset_values(self.iface["ruga_wrinkles"], FOLDS_PRESET)

        def network(nt, em, wparams=None):
            w = self._script(nt, W, wparams)
            m = self._script(nt, M)
            link_layers(nt, w, m)
            rough = m.outputs.get("roughness") or w.outputs["roughness"]
            nt.links.new(m.outputs["height"], em.inputs["Color"])
            nt.links.new(rough, em.inputs["Strength"])

        maps = {f"map{i + 1}": m for i, m in enumerate(self.maps)}
        # every map answers on the x-compressed plane (any direction but 90 degrees is shortened there)
        angles = {f"map{i + 1}_angle": a for i, a in enumerate((0.0, 30.0, 150.0, 60.0))}
        wm_params = {k: self.iface["ruga_wrinklemaps"].coerce(k, v) for k, v in {**maps, **angles}.items()}

        def blender_gabor(nt, em):
            tex = nt.nodes.new("ShaderNodeTexGabor")
            tex.gabor_type = "3D"
            tex.inputs["Scale"].default_value = 25.0
            tex.inputs["Anisotropy"].default_value = 1.0
            nt.links.new(tex.outputs["Value"], em.inputs["Color"])

        def voronoi(nt, em):
            tex = nt.nodes.new("ShaderNodeTexVoronoi")
            tex.feature = "F1"
            tex.inputs["Scale"].default_value = 200.0
            nt.links.new(tex.outputs["Distance"], em.inputs["Color"])

        def fbm(nt, em):
            tex = nt.nodes.new("ShaderNodeTexNoise")
            tex.inputs["Scale"].default_value = 100.0
            tex.inputs["Detail"].default_value = 3.0  # 4 octaves
            nt.links.new(tex.outputs["Fac"], em.inputs["Color"])

        return {
            "constant_svm": ("svm", constant_svm),
            "constant_osl": ("osl", constant_osl),
            "ruga_wrinkles": ("osl", single(W, "height")),
            "ruga_microstructure": ("osl", single(M, "height")),
            "network": ("osl", network),
            "ruga_folds": ("osl", single(W, "height", folds)),
            "network_folds": ("osl", lambda nt, em: network(nt, em, folds)),
            "osl_gabor": ("osl", single(self.probes["osl_gabor"], "value")),
            "worley4": ("osl", single(self.probes["worley4"], "value")),
            "wrinklemaps4": ("osl", single(self.iface["ruga_wrinklemaps"].path, "height", wm_params)),
            "texture_blend4": ("osl", single(self.probes["texture_blend4"], "value", maps)),
            "blender_gabor": ("svm", blender_gabor),
            "blender_voronoi_f1": ("svm", voronoi),
            "blender_noise_fbm4": ("svm", fbm),
        }

    # ------------------------------------------------------------------------------------------ timing
    def time_render(self, backend: str) -> float:
        sc = self.session.scene
        sc.cycles.shading_system = backend == "osl"
        sc.cycles.samples = self.spp
        sc.cycles.use_denoising = False
        sc.render.resolution_x = sc.render.resolution_y = self.res
        t = self.clock()
        with silenced():
            self.session.bpy.ops.render.render(write_still=False)
        return self.clock() - t

    def measure(self, names: list[str]) -> dict[str, dict[str, float]]:
        setups = self.setups()
        out: dict[str, dict[str, float]] = {}
        samples = self.res * self.res * self.spp
        for name in names:
            backend, build = setups[name]
            self._material(build)
            self.time_render(backend)  # warm-up: OSL optimisation + JIT
            times = [self.time_render(backend) for _ in range(self.repeats)]
            out[name] = {"backend": backend, "min_s": min(times), "median_s": statistics.median(times)}
            _log(f"  {name:22s} {backend}  min {min(times):.3f} s  median {statistics.median(times):.3f} s")
        for name, rec in out.items():
            base = out["constant_" + rec["backend"]]
            rec["ns_per_sample_min"] = max(rec["min_s"] - base["min_s"], 0.0) / samples * 1e9
            rec["ns_per_sample_median"] = max(rec["median_s"] - base["median_s"], 0.0) / samples * 1e9
        return out


def _displacement(bench: Bench, res: int, spp: int) -> dict[str, Any]:
    """Elbow frame 25: bump + b2r on the base mesh vs the baked height as true displacement (adaptive, 1 px)."""
    s = bench.session
    bpy = s.bpy
    sc = s.scene
    bench.use_scene(ELBOW, 25, "elbow")
    wr = bench.iface["ruga_wrinkles"]
    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="ruga-bench-") as tmp:
        # the height as a texture (the same look for the displaced mesh), baked at 2048^2
        s.set_shader(wr, {"filter_width": 0.0})
        height = s.bake("height", 2048 if res >= 512 else 512, 2048 if res >= 512 else 512)
        hpath = os.path.join(tmp, "height.exr")
        write_exr(hpath, height)
        images = {}
        for mode in ("bump", "displacement"):
            mat = {"base_color": [0.8, 0.52, 0.42], "roughness": 0.4}
            s.set_beauty([(wr, {})], mat, env_strength=0.0, sun_direction=(0.0, 0.5, -0.85), sun_strength=3.0,
                         b2r=(mode == "bump"))
            nt = s.material.node_tree
            for ob in s.objects:
                for m in list(ob.modifiers):
                    ob.modifiers.remove(m)
            if mode == "displacement":
                bsdf = nt.nodes["Principled BSDF"]
                for link in list(bsdf.inputs["Normal"].links):
                    nt.links.remove(link)
                img = nt.nodes.new("ShaderNodeTexImage")
                img.image = bpy.data.images.load(hpath)
                img.image.colorspace_settings.name = "Non-Color"
                uv = nt.nodes.new("ShaderNodeUVMap")
                uv.uv_map = "st"
                nt.links.new(uv.outputs["UV"], img.inputs["Vector"])
                disp = nt.nodes.new("ShaderNodeDisplacement")
                disp.inputs["Midlevel"].default_value = 0.0
                disp.inputs["Scale"].default_value = 1.0
                nt.links.new(img.outputs["Color"], disp.inputs["Height"])
                nt.links.new(disp.outputs["Displacement"], nt.nodes["Material Output"].inputs["Displacement"])
                s.material.displacement_method = "DISPLACEMENT"
                for ob in s.objects:  # Blender 5: adaptive subdivision lives on the modifier
                    mod = ob.modifiers.new("adaptive", "SUBSURF")
                    mod.subdivision_type = "SIMPLE"
                    mod.levels = mod.render_levels = 1
                    mod.use_adaptive_subdivision = True
                    mod.adaptive_space = "PIXEL"
                    mod.adaptive_pixel_size = 1.0
            s.look_at(ELBOW_VIEWS[0].eye, ELBOW_VIEWS[0].target, res, res)
            sc.render.use_stamp_memory = True
            png = os.path.join(os.environ.get("RUGA_BENCH_KEEP", tmp), f"{mode}.png")
            t = time.perf_counter()
            data = s.render_beauty(png, res, res, spp, view="Standard", denoise=False)
            elapsed = time.perf_counter() - t
            exr = os.path.join(tmp, f"{mode}.exr")
            sc.render.image_settings.file_format = "OPEN_EXR"
            bpy.data.images["Render Result"].save_render(exr, scene=sc)
            result[mode] = {"time_s": elapsed, "peak_memory_mb": _peak_memory(exr)}
            images[mode] = data[..., :3]
            for ob in s.objects:
                for m in list(ob.modifiers):
                    ob.modifiers.remove(m)
        a, b = images["bump"], images["displacement"]
        result["image_rmse"] = float(np.sqrt(np.mean((a - b) ** 2)))
        result["image_mean"] = float(np.mean(b))
    return result


def _peak_memory(exr: str) -> float | None:
    """Cycles' peak memory from the render's stamp metadata (MB), if present."""
    ensure_bpy_site()
    import OpenImageIO as oiio  # bpy's own library: on the path once site.bpyenv puts bpy's site first

    inp = oiio.ImageInput.open(exr)
    if inp is None:
        return None
    spec = inp.spec()
    inp.close()
    for a in spec.extra_attribs:
        if "memory" in a.name.lower():
            text = str(a.value)
            for tok in text.replace("M", " M").split():
                try:
                    v = float(tok)
                except ValueError:
                    continue
                return v
    return None


def _harness_cost(quick: bool) -> dict[str, float]:
    """Process start + import + first bake (JIT) as a user sees it, and warm bakes in one process."""
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([RUGA_COMMAND, "bake", PLANE, "--shader", "ruga_wrinkles",
                        "--res", "64", "-o", f"height={os.path.join(tmp, 'h.exr')}"], capture_output=True, check=True)
    cold = time.perf_counter() - t
    s = Session()
    s.load_stage(read_stage(PLANE))
    s.set_shader(ShaderInterface.load("ruga_wrinkles"), {})
    s.bake("height", 64, 64)
    n = 5 if quick else 20
    t = time.perf_counter()
    for _ in range(n):
        s.bake("height", 64, 64)
    warm = (time.perf_counter() - t) / n
    return {"cold_bake_process_s": cold, "warm_bake_64_s": warm, "warm_bakes_per_s": 1.0 / warm}


def _growth(bench: Bench) -> list[dict[str, Any]]:
    """Cost of ruga_wrinkles with impulses, of ruga_microstructure with its cell and distortion octaves, and of
    the full network with resolution (same spp, each resolution against its own constant baseline)."""
    rows = []
    setups = bench.setups()
    W = bench.iface["ruga_wrinkles"].path
    M = bench.iface["ruga_microstructure"].path
    cases: list[tuple[str, str, Any, Callable[[Any, Any], None]]] = []
    for shader, path, param, values in (("ruga_wrinkles", W, "impulses", (4, 8, 16)),
                                         ("ruga_microstructure", M, "cell_octaves", (1, 2, 3)),
                                         ("ruga_microstructure", M, "distortion_octaves", (1, 3, 5))):
        for v in values:
            def build(nt, em, path=path, param=param, v=v):
                nt.links.new(bench._script(nt, path, {param: v}).outputs["height"], em.inputs["Color"])
            cases.append((shader, param, v, build))
    full = bench.res
    cases += [("network", "resolution", r, setups["network"][1]) for r in (full // 4, full // 2)]

    def timed(build: Callable[[Any, Any], None]) -> float:
        bench._material(build)
        bench.time_render("osl")
        return min(bench.time_render("osl") for _ in range(max(1, bench.repeats)))

    base = {full: timed(setups["constant_osl"][1])}
    for shader, param, value, build in cases:
        res = value if param == "resolution" else full
        bench.res = res
        try:
            if res not in base:
                base[res] = timed(setups["constant_osl"][1])
            t = timed(build)
        finally:
            bench.res = full
        rows.append({"shader": shader, "param": param, "value": value,
                     "ns_per_sample": max(t - base[res], 0.0) / (res * res * bench.spp) * 1e9})
        _log(f"  growth {shader} {param}={value}: {rows[-1]['ns_per_sample']:.0f} ns/sample")
    return rows


def _osl_version() -> str:
    """The OSL version Cycles was built with (e.g. "1.14.7"), or "" where the build does not say."""
    try:
        import _cycles  # Blender: loaded when a session starts

        return ".".join(p.strip() for p in str(_cycles.osl_version_string).split(","))
    except (ImportError, AttributeError):
        return ""


def bar_chart(record: dict[str, Any], path: str) -> None:
    """Horizontal bars of ns/sample (median) per setup, plane scene."""
    from PIL import Image, ImageDraw, ImageFont  # Pillow: only where an image is written

    plane = record["plane"]
    items = sorted(((k, v["ns_per_sample_median"]) for k, v in plane.items() if not k.startswith("constant")),
                   key=lambda kv: kv[1])
    font = ImageFont.load_default(size=14)
    W, row = 760, 26
    img = Image.new("RGB", (W, 60 + row * len(items)), (250, 250, 250))
    d = ImageDraw.Draw(img)
    d.text((10, 10), f"ns per shading sample (median, minus constant baseline), {record['settings']['res']}^2 "
                     f"x {record['settings']['spp']} spp, plane", font=font, fill=(20, 20, 20))
    peak = max(v for _, v in items) or 1.0
    for i, (k, v) in enumerate(items):
        y = 40 + i * row
        colour = (200, 80, 60) if k.startswith("ruga") or k == "network" else (90, 120, 180)
        d.text((10, y + 4), k, font=font, fill=(20, 20, 20))
        d.rectangle([200, y + 4, 200 + int((W - 300) * v / peak), y + row - 4], fill=colour)
        d.text((210 + int((W - 300) * v / peak), y + 4), f"{v:.0f}", font=font, fill=(20, 20, 20))
    save_image(img, path)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("--quick", action="store_true", help="256^2 at 4 spp, fewer repeats (minutes -> seconds)")
    p.add_argument("--repeats", type=int, default=None, help="timed renders per setup (default 3, quick 2)")
    p.add_argument("--threads", type=int, default=0, help="render threads (0: all cores)")
    p.add_argument("--json", dest="json_out", help="write the record as JSON")
    p.add_argument("--png", help="write a bar chart")
    p.add_argument("--skip-displacement", action="store_true", help="skip the bump vs displacement comparison")
    p.add_argument("--skip-growth", action="store_true", help="skip the cost growth tables (impulses, octaves, resolution)")
    p.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                   help="time renders by elapsed time (wall, default) or by this process's CPU time (cpu: steadier on a "
                        "machine shared with other jobs; the render threads are this process's)")
    return p


def run(args: argparse.Namespace) -> int:
    res, spp = (256, 4) if args.quick else (1024, 16)
    repeats = args.repeats or (2 if args.quick else 3)
    t0 = time.time()
    bench = Bench(res, spp, repeats, args.threads, args.clock)
    import bpy  # Blender: loaded when a session starts

    names = ["constant_svm", "constant_osl", "ruga_wrinkles", "ruga_folds", "ruga_microstructure", "network",
             "network_folds", "osl_gabor", "worley4", "blender_gabor", "blender_voronoi_f1", "blender_noise_fbm4",
             "wrinklemaps4", "texture_blend4"]
    record: dict[str, Any] = {
        "settings": {"res": res, "spp": spp, "repeats": repeats, "threads": bench.session.scene.render.threads,
                     "clock": args.clock},
        "machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count(), "python": platform.python_version(),
                    "blender": bpy.app.version_string, "osl": _osl_version()},
    }
    _log(f"plane {res}^2 x {spp} spp, {repeats} repeats")
    bench.use_scene(PLANE, None, "plane")
    record["plane"] = bench.measure(names)
    _log("elbow")
    bench.use_scene(ELBOW, 25, "elbow")
    record["elbow"] = bench.measure(["constant_svm", "constant_osl", "ruga_wrinkles", "network", "blender_gabor"])

    if os.path.exists(FACE):
        _log("face (ICT, smile)")
        bench.use_scene(FACE, 30, "face")
        record["face"] = bench.measure(["constant_svm", "constant_osl", "ruga_wrinkles", "ruga_folds", "network",
                                        "network_folds", "blender_gabor"])
    bench.use_scene(PLANE, None, "plane")
    if not args.skip_growth:
        _log("growth")
        record["growth"] = _growth(bench)
        record["growth"].append({"shader": "network", "param": "resolution", "value": res,  # from the plane table
                                 "ns_per_sample": record["plane"]["network"]["ns_per_sample_min"]})
    if not args.skip_displacement:
        _log("bump + b2r vs displacement")
        record["displacement"] = _displacement(bench, 256 if args.quick else 512, 4 if args.quick else 16)
    _log("harness")
    record["harness"] = _harness_cost(args.quick)
    p = record["plane"]
    ns = lambda k: p[k]["ns_per_sample_median"] or 1e-9  # noqa: E731
    ratios = {
        "wrinkles_vs_osl_gabor": ns("ruga_wrinkles") / ns("osl_gabor"),
        "wrinkles_vs_blender_gabor": ns("ruga_wrinkles") / ns("blender_gabor"),
        "microstructure_vs_blender_gabor": ns("ruga_microstructure") / ns("blender_gabor"),
        "network_vs_blender_gabor": ns("network") / ns("blender_gabor"),
        "folds_vs_osl_gabor": ns("ruga_folds") / ns("osl_gabor"),
        "network_folds_vs_blender_gabor": ns("network_folds") / ns("blender_gabor"),
        "wrinklemaps4_vs_texture_blend4": ns("wrinklemaps4") / ns("texture_blend4"),
    }
    if "displacement" in record:
        d = record["displacement"]
        mb, md = d["bump"]["peak_memory_mb"], d["displacement"]["peak_memory_mb"]
        ratios["displacement_memory_ratio"] = (md / mb) if (mb and md) else None
        ratios["displacement_time_ratio"] = d["displacement"]["time_s"] / d["bump"]["time_s"]
    record["ratios"] = ratios
    record["goals"] = {
        "wrinkles_vs_osl_gabor <= 1.15": ratios["wrinkles_vs_osl_gabor"] <= 1.15,
        "wrinkles_vs_blender_gabor <= 0.5": ratios["wrinkles_vs_blender_gabor"] <= 0.5,
        "microstructure_vs_blender_gabor <= 0.6": ratios["microstructure_vs_blender_gabor"] <= 0.6,
        "network_vs_blender_gabor <= 0.8": ratios["network_vs_blender_gabor"] <= 0.8,  # the cost budget (docs/performance.md)
        "folds_vs_osl_gabor <= 1.15": ratios["folds_vs_osl_gabor"] <= 1.15,
        "network_folds_vs_blender_gabor <= 0.8": ratios["network_folds_vs_blender_gabor"] <= 0.8,
        "wrinklemaps4_vs_texture_blend4 <= 1.5": ratios["wrinklemaps4_vs_texture_blend4"] <= 1.5,
    }
    record["elapsed_s"] = time.time() - t0
    for k, v in ratios.items():
        print(f"{k:34s} {v:.3f}" if isinstance(v, float) else f"{k:34s} {v}")
    if args.json_out:
        with atomic_output(args.json_out) as tmp, open(tmp, "w") as fh:
            json.dump(record, fh, indent=1)
        print(args.json_out)
    if args.png:
        bar_chart(record, args.png)
        print(args.png)
    return 0
