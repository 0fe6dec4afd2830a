# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Runner for the declarative shader tests and regression images: ``runner.py tests/shaders/<name>`` or
``runner.py tests/regress/<name>``.

Each test directory holds a ``test.toml``::

    description = "what is being proved"
    shader = "test.osl"            # compiled here with -Werror -I include/ -I tests/shaders/include/, or a built shader name
    [[bake]]                        # one `tools/ruga bake` run per entry, exactly as a user would type it
    name = "mode0"                  # images are addressed as "<name>.<output>"
    scene = "plane_rest"            # scenes/<scene>.usda, or a path relative to the test directory
    res = [64, 64]
    frame = 1                       # optional
    params = { mode = 0 }           # optional --param values
    args = ["--subdivision", "none"]  # optional extra arguments
    outputs = ["lam", "coverage"]
    [[render]]                      # one `tools/ruga render` run: a data output, or beauty = true
    name = "cam"
    scene = "elbow"
    output = "tension"              # or: beauty = true (PNG + linear EXR; image "cam.beauty")
    res = [96, 96]
    spp = 4
    [[compare]]                     # optional regression image against ref/, compared by OpenImageIO's idiff
    image = "mode0.lam"
    ref = "ref/lam.exr"
    failthresh = 1e-4               # a pixel fails when any channel differs by more than this
    failpercent = 0.0               # ... and the test fails when more than this percentage of pixels fail
    hardfail = 1e-2                 # ... or when any pixel differs by more than this

and optionally ``check.py`` with ``def check(ctx) -> None`` that asserts against independent references
(NumPy, analytic values); ``ctx.images["mode0.lam"]`` is the (H, W, C) float32 array, ``ctx.repo`` the
checkout, ``ctx.ruga`` the ``tools/ruga`` command, ``ctx.bake``/``ctx.render`` run more of them.

Loops: an entry with ``each = [{case = "a", mode = 0}, {case = "b", mode = 1}]`` stands for one entry per item,
with ``{key}`` in its strings replaced by the item's values (a string that is exactly ``"{key}"`` takes the value
with its type): ``name = "{case}"``, ``params = { mode = "{mode}" }``.

Reference variants: a comparison passes when its image matches ``ref`` or any ``ref/NAME*.EXT`` beside it
(``ref/lam.exr``, ``ref/lam.bpy-5.1.exr``, ...), as OSL's runtest accepts ``ref/out*.exr``; a platform or
renderer update that legitimately changes pixels adds a variant instead of rewriting the reference.
Backends: ``backends = ["cycles", "testshade"]`` (default ``["cycles"]``) runs the same entries and checks on
upstream OSL's testshade too (``runner.py --backend testshade DIR``; ctest registers it as
``testshade/<name>`` when upstream OSL is built). There a ``[[bake]]`` entry's scene names an analytic grid
(rugakit.testshade: the ``plane_*`` scenes, ``plane_rest_centers``, ``bent_sheet``), the test shader is
compiled by the upstream oslc and named shaders come from its build. An entry or a check that only makes sense
on one backend says so: ``backends = ["cycles"]`` in the entry, or ``BACKENDS = {"check_x": ("cycles",)}`` in
check.py (``ctx.backend`` tells a check where it runs).
``RUGA_UPDATE_REFS=1`` rewrites the references of failing (or missing) comparisons only.
``RUGA_TEST_THRESH_SCALE`` scales every threshold (for odd platforms), as OSL's testsuite does. A failed
comparison writes an HTML report (new, reference and difference images side by side) into the test's output
directory, build/tests/<suite>/<name>/report.html (``RUGA_TEST_OUT`` moves build/tests), and prints its path.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from typing import Any

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "tools"))

from rugakit.bpyenv import ensure_bpy_site  # noqa: E402
from rugakit.paths import INCLUDE_DIR, build_dir  # noqa: E402

#: test-only OSL helpers (ruga_test/helpers.h), on the include path of every test shader after include/
TEST_INCLUDE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders", "include")

ensure_bpy_site()
import numpy as np  # noqa: E402

RUGA = os.path.join(REPO, "tools", "ruga")


@dataclass
class Context:
    """What a test's ``check.py`` sees."""

    name: str
    dir: str
    out_dir: str
    spec: dict[str, Any]
    shader: str
    images: dict[str, np.ndarray] = field(default_factory=dict)
    logs: dict[str, str] = field(default_factory=dict)
    backend: str = "cycles"
    shaders: dict[str, str] = field(default_factory=dict)  # backend -> the test shader (.oso or name)
    repo: str = REPO  # the checkout
    ruga: str = RUGA  # the tools/ruga command

    def bake(self, name: str, scene: str, outputs: list[str], res: list[int] | None = None,
             params: dict[str, Any] | None = None, frame: float | None = None, args: list[str] | None = None,
             shader: str | None = None, expect_fail: bool = False,
             backend: str | None = None) -> subprocess.CompletedProcess | None:
        """Run ``tools/ruga bake`` (or testshade on the grid standing for ``scene``) and load its outputs into
        :attr:`images` as ``<name>.<output>``. ``backend`` overrides the test's (to compare the two)."""
        from rugakit.harness import read_exr

        backend = backend or self.backend
        if backend == "testshade":
            if frame is not None or args or expect_fail:
                raise AssertionError(f"bake '{name}': frame/args/expect_fail are Cycles-only (mark the entry "
                                     "backends = [\"cycles\"])")
            oso = _testshade_shader(self, shader)
            from rugakit import testshade

            imgs, self.logs[name] = testshade.shade(_tool("testshade"), oso, _grid_oso(self), scene, outputs,
                                                    res or [64], params, self.out_dir, name)
            for o, img in imgs.items():
                self.images[f"{name}.{o}"] = img
            return None
        if shader is None:
            shader = self.shaders.get("cycles") or self.shader

        scene_arg = scene
        local = os.path.join(self.dir, scene)
        if os.path.exists(local):
            scene_arg = local
        cmd = [RUGA, "bake", scene_arg, "--shader", shader, "--res", *map(str, res or [64])]
        if frame is not None:
            cmd += ["--frame", str(frame)]
        for k, v in (params or {}).items():
            v = " ".join(map(str, v)) if isinstance(v, (list, tuple)) else v
            cmd += ["--param", f"{k}={v}"]
        cmd += list(args or [])
        paths = {o: os.path.join(self.out_dir, f"{name}.{o}.exr") for o in outputs}
        for o, p in paths.items():
            cmd += ["-o", f"{o}={p}"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        self.logs[name] = " ".join(cmd) + "\n" + proc.stdout + proc.stderr
        if expect_fail:
            return proc
        if proc.returncode != 0:
            raise AssertionError(f"bake '{name}' failed ({proc.returncode}):\n{self.logs[name]}")
        for o, p in paths.items():
            self.images[f"{name}.{o}"] = read_exr(p)
        return proc

    def compile(self, source: str, backend: str, as_name: str | None = None) -> str:
        """Compile a shader (a path relative to the test directory) with ``backend``'s compiler; return the .oso
        (``as_name`` names it, for shaders of the same file name from different tests)."""
        return compile_test_shader(self.dir, self.out_dir, source, backend, as_name)

    def render(self, name: str, scene: str, output: str, res: list[int], spp: int = 1,
               params: dict[str, Any] | None = None, frame: float | None = None,
               args: list[str] | None = None) -> np.ndarray:
        """Run ``tools/ruga render`` (data render through the scene camera); store ``<name>.<output>``."""
        from rugakit.harness import read_exr

        path = os.path.join(self.out_dir, f"{name}.{output}.exr")
        local = os.path.join(self.dir, scene)
        scene = local if os.path.exists(local) else scene
        if output == "beauty":  # the lit material: PNG + linear EXR beside it
            cmd = [RUGA, "render", scene, "--beauty", "--res", *map(str, res), "--spp", str(spp),
                   "-o", path[:-4] + ".png"]
        else:
            cmd = [RUGA, "render", scene, "--shader", self.shader, "--output", output, "--res", *map(str, res),
                   "--spp", str(spp), "-o", path]
        if frame is not None:
            cmd += ["--frame", str(frame)]
        for k, v in (params or {}).items():
            cmd += ["--param", f"{k}={v}"]
        cmd += list(args or [])
        proc = subprocess.run(cmd, capture_output=True, text=True)
        self.logs[name] = " ".join(cmd) + "\n" + proc.stdout + proc.stderr
        if proc.returncode != 0:
            raise AssertionError(f"render '{name}' failed ({proc.returncode}):\n{self.logs[name]}")
        self.images[f"{name}.{output}"] = read_exr(path)
        return self.images[f"{name}.{output}"]


def compile_test_shader(test_dir: str, out_dir: str, source: str, backend: str = "cycles",
                        as_name: str | None = None) -> str:
    """Compile the test's own shader with warnings as errors, by the compiler of ``backend`` (the OSL
    embedded in bpy for Cycles, the upstream oslc for testshade); return the .oso path."""
    src = os.path.join(test_dir, source)
    sub = os.path.join(out_dir, backend)
    os.makedirs(sub, exist_ok=True)
    oso = os.path.join(sub, (as_name or os.path.splitext(os.path.basename(source))[0]) + ".oso")
    if backend == "testshade":
        cmd = [_tool("oslc"), "-Werror", f"-I{INCLUDE_DIR}", f"-I{TEST_INCLUDE_DIR}", "-o", oso, src]  # (-I glued)
    else:
        cmd = [RUGA, "oslc", "--embedded", "-Werror", "-I", INCLUDE_DIR, "-I", TEST_INCLUDE_DIR, "-o", oso, src]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise AssertionError(f"compiling {src} failed:\n{proc.stdout}{proc.stderr}")
    return oso


def _tool(name: str) -> str:
    """An upstream OSL tool for the testshade backend, or a clear failure."""
    from rugakit.toolchain import find_tool

    path = find_tool(name)
    if path is None:
        raise AssertionError(f"the testshade backend needs upstream {name}: configure with -DRUGA_OSL_UPSTREAM=ON "
                             f"(README: upstream OSL) or set RUGA_{name.upper()}")
    return path


def _testshade_shader(ctx: Context, shader: str | None) -> str:
    """The .oso testshade runs: the test's own shader compiled by the upstream oslc, or a named project shader
    from the upstream build's folder (``$RUGA_UPSTREAM_SHADERS`` overrides it, e.g. for a modified copy)."""
    if shader is None:
        if "testshade" not in ctx.shaders:
            src = ctx.spec.get("shader", "")
            if src.endswith(".osl"):
                ctx.shaders["testshade"] = compile_test_shader(ctx.dir, ctx.out_dir, src, "testshade")
            else:
                ctx.shaders["testshade"] = src
        shader = ctx.shaders["testshade"]
    if shader.endswith(".oso") or os.sep in shader:
        return shader
    if shader.endswith(".osl"):
        return compile_test_shader(ctx.dir, ctx.out_dir, shader, "testshade")
    from rugakit.toolchain import upstream_shader_dir

    folder = os.environ.get("RUGA_UPSTREAM_SHADERS") or upstream_shader_dir()
    path = os.path.join(folder or "", shader + ".oso")
    if not folder or not os.path.isfile(path):
        raise AssertionError(f"no {shader}.oso compiled by the upstream oslc (in {folder}); build first")
    return path


def _grid_oso(ctx: Context) -> str:
    if "grid" not in ctx.shaders:
        from rugakit import testshade

        ctx.shaders["grid"] = testshade.compile_grid_shader(_tool("oslc"), ctx.out_dir)
    return ctx.shaders["grid"]


def _preview(src: str, dst: str, scale: float = 1.0) -> None:
    """An 8-bit PNG of an image for the report (scaled, sRGB)."""
    from rugakit.paths import oiio_tool

    subprocess.run([oiio_tool("oiiotool"), src, "--mulc", repr(scale), "--colorconvert", "linear", "sRGB",
                    "-d", "uint8", "-o", dst], capture_output=True)


def compare(ctx: Context, entry: dict[str, Any], scale: float, report: list[dict[str, str]]) -> str | None:
    """idiff of one image against its reference; returns a failure message or None."""
    from rugakit.harness import read_exr, write_exr

    name = entry["image"]
    img = ctx.images[name]
    ref_path = os.path.join(ctx.dir, entry["ref"])
    failthresh = float(entry.get("failthresh", 1e-6)) * scale
    failpercent = float(entry.get("failpercent", 0.0)) * scale
    hardfail = float(entry.get("hardfail", 3.0e38)) * scale
    update = os.environ.get("RUGA_UPDATE_REFS") == "1"
    new_path = os.path.join(ctx.out_dir, name + ".new.exr")
    write_exr(new_path, img)
    if not os.path.exists(ref_path):
        if update:
            os.makedirs(os.path.dirname(ref_path), exist_ok=True)
            shutil.copyfile(new_path, ref_path)
            print(f"  created reference {ref_path}")
            return None
        return f"{name}: reference {entry['ref']} is missing (RUGA_UPDATE_REFS=1 creates it)"
    variants = _variants(ref_path)
    for variant in variants[1:]:  # another accepted reference matches: pass (the main one is reported)
        if read_exr(variant).shape == img.shape and _idiff(new_path, variant, failthresh, failpercent,
                                                            hardfail, os.path.join(ctx.out_dir, name + ".vdiff.exr"))[0]:
            return None
    ref = read_exr(ref_path)
    if ref.shape != img.shape:
        msg = f"{name}: size/channels {img.shape} differ from {entry['ref']} {ref.shape}"
    else:
        diff = os.path.join(ctx.out_dir, name + ".diff.exr")
        ok, detail = _idiff(new_path, ref_path, failthresh, failpercent, hardfail, diff)
        if ok:
            return None
        msg = (f"{name} vs {entry['ref']}: idiff failthresh {failthresh:g}, failpercent {failpercent:g}, "
               f"hardfail {hardfail:g}: {detail}")
        peak = float(np.abs(np.nan_to_num(img)).max()) or 1.0
        for src, tag, k in ((new_path, "new", 1 / peak), (ref_path, "ref", 1 / peak), (diff, "diff", 10 / peak)):
            _preview(src, os.path.join(ctx.out_dir, f"{name}.{tag}.png"), k)
        report.append({"image": name, "message": msg})
    if update:
        shutil.copyfile(new_path, ref_path)
        print(f"  updated reference {ref_path}")
        return None
    return msg


def _variants(ref_path: str) -> list[str]:
    """The reference and its accepted variants ``NAME*.EXT`` in the same folder (the reference first)."""
    import glob

    stem, ext = os.path.splitext(ref_path)
    others = sorted(p for p in glob.glob(glob.escape(stem) + "*" + ext) if p != ref_path)
    return [ref_path] + others


def _idiff(new: str, ref: str, failthresh: float, failpercent: float, hardfail: float,
           diff: str) -> tuple[bool, str]:
    """OpenImageIO's idiff with the test's thresholds: (passed, the lines that say why not)."""
    from rugakit.paths import oiio_tool

    proc = subprocess.run([oiio_tool("idiff"), "-fail", repr(failthresh), "-failpercent", repr(failpercent),
                           "-hardfail", repr(hardfail), "-o", diff, "-abs", new, ref], capture_output=True, text=True)
    detail = " ".join(ln.strip() for ln in proc.stdout.splitlines() if "error" in ln or "over" in ln)
    return proc.returncode == 0, detail


def expand(entries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Entries with ``each = [...]`` as one entry per item, ``{key}`` placeholders filled (see the docstring)."""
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
            raise AssertionError(f"entry {entry.get('name', '?')}: 'each' must be a list of tables")
        body = {k: v for k, v in entry.items() if k != "each"}
        out += [fill(body, item) for item in items]
    return out


def write_report(ctx: Context, report: list[dict[str, str]]) -> str:
    """HTML page of the failed comparisons: new, reference, difference (x10)."""
    import html

    rows = []
    for r in report:
        n = html.escape(r["image"])
        cells = "".join(f'<td><img src="{n}.{t}.png" width="256"><br>{t}</td>' for t in ("new", "ref", "diff"))
        rows.append(f"<h3>{n}</h3><p>{html.escape(r['message'])}</p><table><tr>{cells}</tr></table>")
    path = os.path.join(ctx.out_dir, "report.html")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(f"<html><head><title>{html.escape(ctx.name)}: regression failures</title></head>"
                 f"<body style='background:#222;color:#ddd;font-family:sans-serif'><h1>{html.escape(ctx.name)}</h1>"
                 + "".join(rows) + "</body></html>")
    return path


def run(test_dir: str, backend: str = "cycles") -> int:
    test_dir = os.path.abspath(test_dir)
    name = os.path.basename(test_dir)
    with open(os.path.join(test_dir, "test.toml"), "rb") as fh:
        spec = tomllib.load(fh)
    for kind in ("bake", "render", "compare"):
        if kind in spec:
            spec[kind] = expand(spec[kind])
    backends = spec.get("backends", ["cycles"])
    if backend not in backends:
        print(f"{test_dir}: test.toml runs on {backends}, not {backend}", file=sys.stderr)
        return 2
    suite = os.path.basename(os.path.dirname(test_dir))
    if backend != "cycles":
        suite = backend
    out_dir = os.path.join(os.environ.get("RUGA_TEST_OUT") or os.path.join(build_dir(), "tests"), suite, name)
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    scale = float(os.environ.get("RUGA_TEST_THRESH_SCALE", "1"))
    t0 = time.time()
    print(f"[{name}] ({backend}) {spec.get('description', '')}")
    failures: list[str] = []
    passed = 0
    try:
        shader = spec.get("shader", "")
        ctx = Context(name, test_dir, out_dir, spec, shader, backend=backend)
        if backend == "cycles" and shader.endswith(".osl"):
            ctx.shader = ctx.shaders["cycles"] = compile_test_shader(test_dir, out_dir, shader)
        for entry in spec.get("bake", []):
            if backend not in entry.get("backends", backends):
                continue
            ctx.bake(entry["name"], entry["scene"], entry["outputs"], entry.get("res"), entry.get("params"),
                     entry.get("frame"), entry.get("args"), entry.get("shader"))
        if backend != "cycles" and (spec.get("render") or spec.get("compare")):
            raise AssertionError("[[render]] and [[compare]] entries are Cycles-only")
        for entry in spec.get("render", []):
            ctx.render(entry["name"], entry["scene"], "beauty" if entry.get("beauty") else entry["output"],
                       entry.get("res", [64, 64]), entry.get("spp", 1), entry.get("params"), entry.get("frame"),
                       entry.get("args"))
        report: list[dict[str, str]] = []
        for entry in spec.get("compare", []):
            msg = compare(ctx, entry, scale, report)
            if msg:
                failures.append(msg)
            else:
                passed += 1
        if report:
            print(f"  report: {write_report(ctx, report)}")
        check_py = os.path.join(test_dir, "check.py")
        if os.path.exists(check_py):
            mod_spec = importlib.util.spec_from_file_location(f"ruga_check_{name}", check_py)
            mod = importlib.util.module_from_spec(mod_spec)
            mod_spec.loader.exec_module(mod)
            checks = [getattr(mod, n) for n in sorted(dir(mod)) if n.startswith("check") and callable(getattr(mod, n))]
            only = getattr(mod, "BACKENDS", {})
            for fn in checks:
                if backend not in only.get(fn.__name__, backends):
                    print(f"  skip {fn.__name__} (runs on {', '.join(only[fn.__name__])} only)")
                    continue
                try:
                    fn(ctx)
                    passed += 1
                    print(f"  ok   {fn.__name__}")
                except AssertionError as exc:
                    failures.append(f"{fn.__name__}: {exc}")
                    print(f"  FAIL {fn.__name__}: {exc}")
    except Exception as exc:  # a broken test counts as a failure, with its traceback
        failures.append(f"{type(exc).__name__}: {exc}")
        traceback.print_exc()
    for f in failures:
        print(f"  FAILED: {f}")
    print(f"[{name}] {time.time() - t0:.1f}s")
    print(f"{passed} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    argv = sys.argv[1:]
    chosen = "cycles"
    if argv[:1] == ["--backend"] and len(argv) >= 2:
        chosen, argv = argv[1], argv[2:]
    if len(argv) != 1 or chosen not in ("cycles", "testshade"):
        print("usage: runner.py [--backend cycles|testshade] tests/{shaders,regress}/<name>", file=sys.stderr)
        sys.exit(2)
    sys.exit(run(argv[0], chosen))
