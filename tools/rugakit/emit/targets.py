# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The genglsl nodes through MaterialX's other hardware generators: Metal (MslShaderGenerator, target genmsl) and
Vulkan GLSL (VkShaderGenerator, GLSL 4.50 with explicit binding layouts), part of ``ruga mtlx --check``.

Neither needs an implementation of its own: MaterialX's genmsl target inherits genglsl (libraries/targets/
genmsl.mtlx), so MslShaderGenerator picks the genglsl nodegraph and function file and translates their GLSL into
Metal by its token rules (``vec3`` -> ``float3``, ``inout`` -> ``thread &``, ``dFdx`` -> ``dfdx``, the functions
inside its ``GlobalContext`` struct); VkShaderGenerator is the genglsl target itself. Each node (bound as
emit.glsl.node_output binds it: its primvars through geompropvalues) is generated with both.

The Vulkan GLSL is compiled to SPIR-V, both stages, where ``glslangValidator`` is on PATH (Debian package
glslang-tools; else the report says it was not compiled). MaterialX 1.39.3's VkShaderGenerator writes code that
does not compile for any node that reads geometry (its standard position node feeding noise3d as well): it
declares the vertex data as loose ``layout (location = k)`` variables but reads and writes them as members of a
block ``vd`` it never declares, and a geompropvalue's varying takes the name of its vertex input (declared
twice in the vertex stage). Two fix-ups of the text (vulkan_fixups) repair both without touching the nodes'
code: the vertex stage's outputs become ``vd_<name>`` and ``vd.`` ``vd_``, the pixel stage's ``vd.`` goes (stages
match by location). The Metal source is generated only: no Metal compiler runs off macOS. One construct in it is
known not to be Metal: GLSL's two-argument ``atan(y, x)`` (OSL's ``atan2``, ruga/glsl/prelude.h), which Metal
spells ``atan2`` and MaterialX's token rules leave as it is.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from typing import Any

from ..site.errors import RugaError
from ..site.glsl import ruga_materialx_glsl, ruga_materialx_libraries
from .glsl import GLSL_SHADERS, node_output

#: the validator that compiles Vulkan GLSL to SPIR-V
GLSLANG = "glslangValidator"
#: MaterialX's stage names -> glslang's
STAGES = {"vertex": "vert", "pixel": "frag"}


#: a vertex stage output of VkShaderGenerator: ``layout (location = k) out TYPE NAME;``
_VK_OUTPUT = re.compile(r"(layout \(location = \d+\) out \w+ )(\w+);")


def vulkan_fixups(stage: str, code: str) -> str:
    """The two repairs of MaterialX 1.39.3's Vulkan GLSL (module doc) for one stage ("vertex" or "pixel")."""
    if stage == "vertex":
        return _VK_OUTPUT.sub(r"\1vd_\2;", code).replace("vd.", "vd_")
    return code.replace("vd.", "")


def _spirv(name: str, shader: Any) -> str:
    """Compile both stages of a Vulkan GLSL shader with glslangValidator (``-V``: SPIR-V for Vulkan); the report
    line. A compile error raises with the validator's log."""
    with tempfile.TemporaryDirectory(prefix="ruga-vk-") as work:
        for stage, ext in STAGES.items():
            src = os.path.join(work, f"{name}.{ext}")
            with open(src, "w", encoding="utf-8") as fh:
                fh.write(vulkan_fixups(stage, shader.getSourceCode(stage)))
            proc = subprocess.run([GLSLANG, "-V", "-o", os.path.join(work, f"{name}.{ext}.spv"), src],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                log = (proc.stdout + proc.stderr).strip().splitlines()
                raise RugaError(f"the Vulkan GLSL MaterialX generates for {name} ({stage}) does not compile: "
                                + " | ".join(log[-6:]))
    return "compiled to SPIR-V by glslangValidator, after the fix-ups of MaterialX's output"


def check_targets(lib: str, names: list[str]) -> list[str]:
    """Generate each genglsl node's Metal and Vulkan GLSL (module doc) and compile the Vulkan GLSL where
    glslangValidator is installed; return report lines. The generated code must call the node's function."""
    names = [n for n in names if n in GLSL_SHADERS]
    genglsl = os.path.join(lib, "genglsl")
    if not names or not os.path.isfile(os.path.join(genglsl, "ruga_genglsl_impl.mtlx")):
        return [f"skipped: Metal and Vulkan GLSL (no genglsl library in {genglsl})"] if names else []
    m = ruga_materialx_glsl()
    libs, search = ruga_materialx_libraries(m["mx"], [os.path.join(lib, "ruga_defs.mtlx"),
                                                      os.path.join(genglsl, "ruga_genglsl_impl.mtlx")])
    generators = {"Metal (genmsl)": m["gen_msl"].MslShaderGenerator.create(),
                  "Vulkan GLSL 4.50": m["gen_glsl"].VkShaderGenerator.create()}
    report = []
    for label, generator in generators.items():
        context = m["gen_shader"].GenContext(generator)
        for folder in (search, m["mx"].FilePath(genglsl)):
            context.registerSourceCodeSearchPath(folder)
        for name in names:
            _doc, out, _bound = node_output(m["mx"], libs, name)  # the document keeps the output alive
            try:
                shader = generator.generate(f"mx_{name}_{generator.getTarget()}", out, context)
            except Exception as exc:  # MaterialX's ExceptionShaderGenError
                raise RugaError(f"MaterialX's {label} generator failed for {name}: {exc}") from None
            if f"mx_{name}(" not in shader.getSourceCode("pixel"):
                raise RugaError(f"the {label} shader MaterialX generates for {name} does not call mx_{name}")
            if "Vulkan" in label:
                how = _spirv(name, shader) if shutil.which(GLSLANG) else f"not compiled: no {GLSLANG} (glslang-tools)"
            else:
                how = "not compiled: no Metal compiler off macOS"
            report.append(f"generated: {label} shader for node {name} ({how})")
    return report
