# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The ``ruga`` command: one entry point, one module per subcommand.

Every :class:`~rugakit.errors.RugaError` is printed as one line ``ruga <command>: error: <message>`` and
turned into a non-zero exit status; Ctrl-C exits with 130. Modules are imported only when their subcommand
runs, so ``ruga info`` never pays for importing the renderer.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Any, Callable

from . import __version__
from .errors import RugaError

#: the modules requirements/eval.txt adds (the tests and the evaluation tools), absent from a runtime-only build
EVAL_MODULES = {"skimage", "scipy", "pyrtools", "cma", "matplotlib", "pytest"}

# subcommand -> (module, one-line summary)
COMMANDS: dict[str, tuple[str, str]] = {
    "oslc": ("oslc", "compile an OSL shader (oslc-compatible; uses a real oslc's options)"),
    "info": ("info", "print a compiled shader's parameters, outputs and metadata"),
    "presets": ("presets", "list the material presets (mode, summary); one in full with its values"),
    "bake": ("bake", "evaluate a shader over the UV space of a USD scene into float EXRs"),
    "render": ("render", "render a USD scene's camera: a shader output as data, or a beauty image"),
    "b2r": ("b2r", "bake a height map's slope moments into a mip-mapped texture (bump-to-roughness)"),
    "scenes": ("scenes", "regenerate the reference scenes in scenes/ (or --check them)"),
    "contact": ("contact", "contact sheet of the tension map over an animation"),
    "sweep": ("sweep", "labelled contact sheet over a grid of two shader parameters (rho x omega by default)"),
    "regress": ("regress", "run folders of render specs against reference images (idiff thresholds, JUnit XML, HTML)"),
    "bench": ("bench", "cost per shading sample against the alternatives, bump vs displacement, harness cost"),
    "lint": ("lint", "check compiled shaders against the RenderMan OSL pattern rules"),
    "mtlx": ("mtlx", "write MaterialX nodedefs with genosl implementations (--check: validate, generate, compile)"),
    "usdshade": ("usdshade", "write the UsdShade materials in scenes/materials (--check: usdchecker rules)"),
    "addon": ("addon_build", "build the Blender add-on zip build/ruga_blender.zip"),
    "microsheet": ("microsheet", "contact sheets of ruga_microstructure per preset over cell density, distortion and sigma_t"),
    "iqa": ("iqa", "compare height maps with image-quality and texture-statistics metrics (table, JSON, heatmap)"),
    "control": ("control", "run the control group that decides which texture metrics to trust"),
    "analyze": ("analyze", "measure an exemplar's microstructure and suggest ruga_microstructure parameters"),
    "fit": ("fit", "fit ruga_microstructure's parameters to an exemplar (CMA-ES on the trusted metrics)"),
    "wrinklemap": ("wrinklemap", "bake the folds at a peak frame into a wrinkle map for ruga_wrinklemaps (bump slopes, with its direction)"),
    "strain": ("strain", "author per-vertex strain primvars on a USD scene (continuous strain across triangles)"),
    "facemask": ("facemask", "paint a face's skin regions (eyes, cheek, forehead) from its rest geometry: USD primvars, UDIM textures"),
    "demo": ("demo", "render the demo images (Fig. 1, the bend, tension map, sweep) into build/demo/"),
}


class HelpFormatter(argparse.HelpFormatter):
    """Every option's default in ``--help`` (``(default: X)``), unless its help already names it or it has none
    worth showing (None, False, an empty list)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if ("default" in text.lower() or default is None or default is False or default == argparse.SUPPRESS
                or default == [] or not action.option_strings):
            return text
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else default
        return f"{text} (default: {shown})"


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


def module_main(command: str, build_parser_fn: "Callable[[argparse.ArgumentParser], Any]",
                run_fn: "Callable[[argparse.Namespace], Any]", argv: list[str] | None = None) -> int:
    """``python -m rugakit.<module>`` for a subcommand module: its parser and ``run``, a RugaError as one line
    ``ruga <command>: error: ...`` and its exit status (what ``tools/ruga <command>`` does too)."""
    p = argparse.ArgumentParser(prog=f"ruga {command}", formatter_class=HelpFormatter)
    build_parser_fn(p)
    try:
        return int(run_fn(p.parse_args(argv)) or 0)
    except RugaError as exc:
        print(f"ruga {command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
