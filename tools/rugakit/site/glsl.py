# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""MaterialX's GLSL renderer, driven off-screen: generate a node's GLSL (GlslShaderGenerator), compile and link
it (GlslRenderer, a GLX context on the display :func:`rugakit.site.display.ruga_display` provides: Mesa's
llvmpipe under Xvfb on a machine without a GPU) and read a float framebuffer back into NumPy.

It needs the PyPI ``MaterialX`` wheel (requirements/render.txt), whose PyMaterialXRenderGlsl bpy's embedded
MaterialX lacks: run it in a process that does not put bpy's site first (``python -m rugakit.site.glsl``).

``python -m rugakit.site.glsl --probe [--size N]`` renders two standard-library nodes (``ramplr``,
``ramptb``) in texture space and prints, as JSON, what each step cost and the largest error against the exact
ramp: the check that headless GLSL works on this machine.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import sys
import time
from typing import Any

import numpy as np

from .display import ruga_display
from .errors import RugaError


def ruga_materialx_glsl() -> dict[str, Any]:
    """The MaterialX modules the GLSL path uses (``mx``, ``gen_shader``, ``gen_glsl``, ``gen_msl``, ``render``,
    ``render_glsl``), with a clear error where this MaterialX has no GLSL renderer."""
    try:
        import MaterialX as mx
        from MaterialX import PyMaterialXGenGlsl as gen_glsl
        from MaterialX import PyMaterialXGenMsl as gen_msl
        from MaterialX import PyMaterialXGenShader as gen_shader
        from MaterialX import PyMaterialXRender as render
        from MaterialX import PyMaterialXRenderGlsl as render_glsl
    except ImportError as exc:
        raise RugaError(f"the GLSL backend needs the PyPI 'MaterialX' wheel with PyMaterialXRenderGlsl ({exc}): "
                        "re-run 'cmake -S . -B build' to install requirements/render.txt, and run it in a "
                        "process that does not put bpy's site first") from None
    return {"mx": mx, "gen_shader": gen_shader, "gen_glsl": gen_glsl, "gen_msl": gen_msl, "render": render,
            "render_glsl": render_glsl}


def ruga_materialx_libraries(mx: Any, libraries: list[str] | None = None) -> tuple[Any, Any]:
    """MaterialX's standard libraries and then ``libraries`` (file paths) in one document, with the default data
    search path: (document, search path). ``mx``: the MaterialX module (the PyPI wheel's for the GLSL path,
    bpy's for genosl)."""
    search = mx.getDefaultDataSearchPath()
    libs = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), search, libs)
    for path in libraries or []:
        mx.loadLibrary(mx.FilePath(path), libs)
    return libs, search


def _image_buffer(image: Any) -> np.ndarray:
    """A float MaterialX Image's pixels as a writable (height, width, channels) view of its buffer, row 0 first."""
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype = ctypes.c_void_p
    get_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(image.getResourceBuffer(), None)
    h, w, c = image.getHeight(), image.getWidth(), image.getChannelCount()
    buf = (ctypes.c_float * (h * w * c)).from_address(address)
    return np.ctypeslib.as_array(buf).reshape(h, w, c)


def image_array(image: Any) -> np.ndarray:
    """A float MaterialX Image as a (height, width, channels) array, row 0 first as the Image stores it (the
    framebuffer's bottom row: v = 0 in texture space)."""
    return _image_buffer(image).copy()


class GlslTarget:
    """One off-screen GLSL renderer of a fixed size, with the standard libraries loaded; use inside
    ``ruga_display()``."""

    def __init__(self, width: int, height: int, libraries: list[str] | None = None) -> None:
        m = ruga_materialx_glsl()
        self.m = m
        self.libs, self.search = ruga_materialx_libraries(m["mx"], libraries)
        self.renderer = m["render_glsl"].GlslRenderer.create(width, height, m["render"].BaseType.FLOAT)
        try:
            self.renderer.initialize()
        except Exception as exc:  # MaterialX's ExceptionRenderError
            raise RugaError(f"no OpenGL context for the GLSL renderer: {exc}") from None
        self.renderer.setImageHandler(m["render_glsl"].GLTextureHandler.create(m["render"].StbImageLoader.create()))
        self.generator = m["gen_glsl"].GlslShaderGenerator.create()
        self.context = m["gen_shader"].GenContext(self.generator)
        self.context.registerSourceCodeSearchPath(self.search)

    def add_source_path(self, folder: str) -> None:
        """Let generated shaders include source files (implementations, headers) from ``folder``."""
        self.context.registerSourceCodeSearchPath(self.m["mx"].FilePath(folder))

    def compile(self, element: Any, name: str) -> Any:
        """Generate the GLSL shader of ``element`` (a node or output) and compile and link it; return the
        MaterialX Shader. A compile error raises RugaError with the driver's log."""
        try:
            shader = self.generator.generate(name, element, self.context)
        except Exception as exc:
            raise RugaError(f"MaterialX genglsl failed for {name}: {exc}") from None
        try:
            self.renderer.createProgram(shader)
            self.renderer.validateInputs()
        except Exception as exc:  # ExceptionRenderError carries the GL compile/link log
            raise RugaError(f"the GLSL MaterialX generates for {name} does not compile: {exc}") from None
        return shader

    def float_texture(self, path: str, pixels: np.ndarray) -> None:
        """Make ``path`` (a .hdr file name, which it writes) the float texture ``pixels`` ((height, width, 3),
        row 0 the top row, as MaterialX uploads an image) for every sampler bound to that name. MaterialX's
        image loader reads no EXR, and its .hdr (RGBE) keeps 8 bits per channel: so a placeholder of that size is
        written and loaded into the renderer's image cache, as a 32-bit float image, and its pixels are then
        replaced by ``pixels`` in the cache, before any program uploads it."""
        mx, render = self.m["mx"], self.m["render"]
        h, w, c = pixels.shape
        if c != 3:
            raise RugaError(f"{path}: a float texture here has 3 channels, not {c}")
        blank = render.Image.create(w, h, 3, render.BaseType.FLOAT)
        blank.createResourceBuffer()
        _image_buffer(blank)[:] = 0.0
        handler = self.renderer.getImageHandler()
        if not handler.saveImage(mx.FilePath(path), blank, False):
            raise RugaError(f"cannot write the texture placeholder {path}")
        image = handler.acquireImage(mx.FilePath(path))
        if image.getBaseType() != render.BaseType.FLOAT or (image.getWidth(), image.getHeight()) != (w, h):
            raise RugaError(f"MaterialX did not load {path} as a {w}x{h} float image")
        _image_buffer(image)[:] = pixels.astype(np.float32)

    def render_texture_space(self) -> np.ndarray:
        """Draw the compiled program over texture space [0, 1]^2 (one quad) and read the framebuffer back."""
        mx = self.m["mx"]
        self.renderer.renderTextureSpace(mx.Vector2(0, 0), mx.Vector2(1, 1))
        return image_array(self.renderer.captureImage(None))


def _ramp_error(target: GlslTarget, category: str, size: int) -> tuple[float, float]:
    """Render one standard ramp node 0 -> 1 in texture space (ramplr along u; ramptb along v, image row 0 being
    v = 0); return (seconds, max error against the exact ramp at the pixel centres)."""
    doc = target.m["mx"].createDocument()
    doc.importLibrary(target.libs)
    node = doc.addNode(category, "ramp", "float")
    node.setInputValue("valuel" if category == "ramplr" else "valuet", 0.0)
    node.setInputValue("valuer" if category == "ramplr" else "valueb", 1.0)
    t0 = time.perf_counter()
    target.compile(node, f"probe_{category}")
    img = target.render_texture_space()[:, :, 0]
    seconds = time.perf_counter() - t0
    centres = (np.arange(size) + 0.5) / size
    exact = np.tile(centres, (size, 1)) if category == "ramplr" else np.tile(centres[:, None], (1, size))
    return seconds, float(np.abs(img - exact).max())


def probe(size: int = 256) -> dict[str, Any]:
    """Open a display and a GLSL renderer and render two ramps; what each step cost and how exact it was."""
    report: dict[str, Any] = {"size": size}
    t0 = time.perf_counter()
    ruga_materialx_glsl()
    report["import_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    with ruga_display() as display:
        report["display"] = display
        report["display_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        target = GlslTarget(size, size)
        report["renderer_s"] = time.perf_counter() - t0
        with open("/proc/self/maps", encoding="utf-8") as fh:
            drivers = sorted({line.split()[-1] for line in fh if "_dri.so" in line})
        report["dri_drivers"] = drivers
        for category in ("ramplr", "ramptb"):
            seconds, error = _ramp_error(target, category, size)
            report[f"{category}_s"] = seconds
            report[f"{category}_max_error"] = error
    return report


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.site.glsl --probe``: print the probe's report as JSON."""
    p = argparse.ArgumentParser(prog="python -m rugakit.site.glsl", description=__doc__.split("\n\n")[0])
    p.add_argument("--probe", action="store_true", help="render two standard ramps headless and report the cost")
    p.add_argument("--size", type=int, default=256, help="probe image size in pixels (default 256)")
    args = p.parse_args(argv)
    if not args.probe:
        p.print_help()
        return 2
    if args.size < 1 or args.size > 8192:
        print("python -m rugakit.site.glsl: error: --size must be in [1, 8192]", file=sys.stderr)
        return 2
    try:
        print(json.dumps(probe(args.size), indent=1))
    except RugaError as exc:
        print(f"rugakit.site.glsl: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
