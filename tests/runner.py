# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Runner for the declarative shader tests: ``runner.py tests/shaders/<name>``.

Each test directory holds a ``test.toml`` in the render-spec format of ``ruga regress`` (rugakit.evaluate.regress:
[[bake]], [[render]] and [[compare]] entries, ``each`` loops, reference variants), whose ``shader`` may also be
the test's own ``test.osl``, compiled here with -Werror -I include/ -I tests/shaders/include/;
and optionally ``check.py`` with ``def check(ctx) -> None`` that asserts against independent references
(NumPy, analytic values); ``ctx.images["mode0.lam"]`` is the (H, W, C) float32 array, ``ctx.repo`` the
checkout, ``ctx.ruga`` the ``tools/ruga`` command, ``ctx.bake``/``ctx.render`` run more of them.

Backends: ``backends = ["cycles", "testshade"]`` (default ``["cycles"]``) runs the same entries and checks on
upstream OSL's testshade too (``runner.py --backend testshade DIR``; ctest registers it as
``testshade/<name>`` when upstream OSL is built). There a ``[[bake]]`` entry's scene names an analytic grid
(rugakit.render.testshade: the ``plane_*`` scenes, ``plane_rest_centers``, ``bent_sheet``), the test shader is
compiled by the upstream oslc and named shaders come from its build. An entry or a check that only makes sense
on one backend says so: ``backends = ["cycles"]`` in the entry, or ``BACKENDS = {"check_x": ("cycles",)}`` in
check.py (``ctx.backend`` tells a check where it runs).
``RUGA_UPDATE_REFS=1`` rewrites the references of failing (or missing) comparisons only;
``RUGA_TEST_THRESH_SCALE`` scales every threshold. A failed comparison writes an HTML report (new, reference
and difference images side by side) into build/tests/<suite>/<name>/report.html (``RUGA_TEST_OUT`` moves
build/tests) and prints its path. The regression images of tests/regress/ run through ``ruga regress`` itself.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "tools"))

from rugakit.site.bpyenv import ensure_bpy_site  # noqa: E402

ensure_bpy_site()
from rugakit.render import testshade  # noqa: E402
from rugakit.site.paths import INCLUDE_DIR, build_dir  # noqa: E402
from rugakit.evaluate.regress import RUGA, Context, compare, load_spec, run_entries, write_html  # noqa: E402
from rugakit.site.toolchain import find_tool, upstream_shader_dir  # noqa: E402

#: test-only OSL helpers (ruga_test/helpers.h), on the include path of every test shader after include/
TEST_INCLUDE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders", "include")



@dataclass
class TestContext(Context):
    """What a test's ``check.py`` sees: rugakit.evaluate.regress's Context (``bake``, ``render``, ``images``, ``repo``,
    ``ruga``) with the testshade backend and the test's own compiled shaders."""

    shaders: dict[str, str] = field(default_factory=dict)  # backend -> the test shader (.oso or name)

    def bake(self, name: str, scene: str, outputs: list[str], res: list[int] | None = None,
             params: dict[str, Any] | None = None, frame: float | None = None, args: list[str] | None = None,
             shader: str | None = None, expect_fail: bool = False,
             backend: str | None = None) -> subprocess.CompletedProcess | None:
        """``ruga bake`` (or testshade on the grid standing for ``scene``), outputs into :attr:`images` as
        ``<name>.<output>``. ``backend`` overrides the test's (to compare the two)."""
        backend = backend or self.backend
        if backend != "testshade":
            return super().bake(name, scene, outputs, res, params, frame, args,
                                shader or self.shaders.get("cycles") or self.shader, expect_fail)
        if frame is not None or args or expect_fail:
            raise AssertionError(f"bake '{name}': frame/args/expect_fail are Cycles-only (mark the entry "
                                 "backends = [\"cycles\"])")
        oso = _testshade_shader(self, shader)
        imgs, self.logs[name] = testshade.shade(_tool("testshade"), oso, _grid_oso(self), scene, outputs,
                                                res or [64], params, self.out_dir, name)
        for o, img in imgs.items():
            self.images[f"{name}.{o}"] = img
        return None

    def compile(self, source: str, backend: str, as_name: str | None = None) -> str:
        """Compile a shader (a path relative to the test directory) with ``backend``'s compiler; return the .oso
        (``as_name`` names it, for shaders of the same file name from different tests)."""
        return compile_test_shader(self.dir, self.out_dir, source, backend, as_name)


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
    path = find_tool(name)
    if path is None:
        raise AssertionError(f"the testshade backend needs upstream {name}: configure with -DRUGA_OSL_UPSTREAM=ON "
                             f"(README: upstream OSL) or set RUGA_{name.upper()}")
    return path


def _testshade_shader(ctx: TestContext, shader: str | None) -> str:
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
    folder = os.environ.get("RUGA_UPSTREAM_SHADERS") or upstream_shader_dir()
    path = os.path.join(folder or "", shader + ".oso")
    if not folder or not os.path.isfile(path):
        raise AssertionError(f"no {shader}.oso compiled by the upstream oslc (in {folder}); build first")
    return path


def _grid_oso(ctx: TestContext) -> str:
    if "grid" not in ctx.shaders:
        ctx.shaders["grid"] = testshade.compile_grid_shader(_tool("oslc"), ctx.out_dir)
    return ctx.shaders["grid"]


def run(test_dir: str, backend: str = "cycles") -> int:
    test_dir = os.path.abspath(test_dir)
    name = os.path.basename(test_dir)
    spec = load_spec(test_dir)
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
        ctx = TestContext(name, test_dir, out_dir, spec, shader, backend=backend)
        if backend == "cycles" and shader.endswith(".osl"):
            ctx.shader = ctx.shaders["cycles"] = compile_test_shader(test_dir, out_dir, shader)
        if backend != "cycles" and (spec.get("render") or spec.get("compare")):
            raise AssertionError("[[render]] and [[compare]] entries are Cycles-only")
        run_entries(ctx, tuple(backends))
        cases = [compare(ctx, entry, scale, os.environ.get("RUGA_UPDATE_REFS") == "1")
                 for entry in spec.get("compare", [])]
        passed += sum(c.ok for c in cases)
        failures += [c.failure or c.error or "" for c in cases if not c.ok]
        if not all(c.ok for c in cases):
            print(f"  report: {write_html(os.path.join(out_dir, 'report.html'), cases, name)}")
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
