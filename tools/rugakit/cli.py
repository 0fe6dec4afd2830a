# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The ``ruga`` command: one entry point, one module per subcommand.

Every :class:`~rugakit.site.errors.RugaError` is printed as one line ``ruga <command>: error: <message>`` and
turned into a non-zero exit status; Ctrl-C exits with 130. Modules are imported only when their subcommand
runs, so ``ruga info`` never pays for importing the renderer.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .contract.command import HelpFormatter
from .site.errors import RugaError

#: the modules requirements/eval.txt adds (the tests and the evaluation tools), absent from a runtime-only build
EVAL_MODULES = {"skimage", "scipy", "pyrtools", "cma", "matplotlib", "pytest"}

# subcommand -> (module, one-line summary)
COMMANDS: dict[str, tuple[str, str]] = {
    "oslc": ("render.oslc", "compile an OSL shader (oslc-compatible; uses a real oslc's options)"),
    "info": ("contract.info", "print a compiled shader's parameters, outputs and metadata"),
    "presets": ("contract.presets", "list the material presets (mode, summary); one in full with its values"),
    "bake": ("render.bake", "evaluate a shader over the UV space of a USD scene into float EXRs"),
    "render": ("render.render", "render a USD scene's camera: a shader output as data, or a beauty image"),
    "b2r": ("author.b2r", "bake a height map's slope moments into a mip-mapped texture (bump-to-roughness)"),
    "scenes": ("author.scenes", "regenerate the reference scenes in scenes/ (or --check them)"),
    "contact": ("show.contact", "contact sheet of the tension map over an animation"),
    "sweep": ("show.sweep", "labelled contact sheet over a grid of two shader parameters (rho x omega by default)"),
    "regress": ("evaluate.regress", "run folders of render specs against reference images (idiff thresholds, JUnit XML, HTML)"),
    "bench": ("show.bench", "cost per shading sample against the alternatives, bump vs displacement, harness cost"),
    "lint": ("emit.lint", "check compiled shaders against the RenderMan OSL pattern rules"),
    "mtlx": ("emit.mtlx", "write MaterialX nodedefs with genosl (and, for ruga_wrinkles, genglsl) implementations (--check: validate, generate, compile)"),
    "usdshade": ("emit.usdshade", "write the UsdShade materials in scenes/materials (--check: usdchecker rules)"),
    "addon": ("emit.addon", "build the Blender add-on zip build/ruga_blender.zip"),
    "microsheet": ("show.microsheet", "contact sheets of ruga_microstructure per preset over cell density, distortion and sigma_t"),
    "iqa": ("evaluate.iqa", "compare height maps with image-quality and texture-statistics metrics (table, JSON, heatmap)"),
    "control": ("evaluate.control", "run the control group that decides which texture metrics to trust"),
    "analyze": ("evaluate.analyze", "measure an exemplar's microstructure and suggest ruga_microstructure parameters"),
    "fit": ("evaluate.fit", "fit ruga_microstructure's parameters to an exemplar (CMA-ES on the trusted metrics)"),
    "wrinklemap": ("author.wrinklemap", "bake the folds at a peak frame into a wrinkle map for ruga_wrinklemaps (bump slopes, with its direction)"),
    "strain": ("author.strain", "author per-vertex strain primvars on a USD scene (continuous strain across triangles)"),
    "facemask": ("author.facemask", "paint a face's skin regions (eyes, cheek, forehead) from its rest geometry: USD primvars, UDIM textures"),
    "demo": ("show.demo", "render the demo images (Fig. 1, the bend, tension map, sweep) into build/demo/"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ruga", description="Ruga: procedural wrinkles for OSL. Tools and harness.")
    parser.add_argument("--version", action="version", version=f"ruga {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, summary) in COMMANDS.items():
        sub.add_parser(name, help=summary, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv or argv[0] not in COMMANDS:
        if argv and not argv[0].startswith("-"):
            parser.error(f"unknown command '{argv[0]}' (commands: {', '.join(COMMANDS)})")
        parser.parse_args(argv)
        parser.print_help()
        return 2
    name, rest = argv[0], argv[1:]
    try:
        module = importlib.import_module(f"rugakit.{COMMANDS[name][0]}")
        if name == "oslc":
            return module.main(rest)
        sub = argparse.ArgumentParser(prog=f"ruga {name}", formatter_class=HelpFormatter)
        module.build_parser(sub)
        return int(module.run(sub.parse_args(rest)) or 0)
    except RugaError as exc:
        print(f"ruga {name}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] not in EVAL_MODULES:
            raise
        print(f"ruga {name}: error: needs the evaluation tools ({exc.name} is not installed): configure with "
              "-DRUGA_EVAL_TOOLS=ON (the default preset: cmake --preset default), which adds "
              "requirements/eval.txt to build/venv", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `ruga info X | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"ruga {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
