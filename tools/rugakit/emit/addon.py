# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga addon``: build the Blender add-on (extension) zip ``build/ruga_blender.zip``.

The zip holds ``addon/ruga_blender/`` (``blender_manifest.toml``, the Python modules), two rugakit modules as
they are, ``wiring.py`` (``tools/rugakit/contract/wiring.py``: the material wiring the harness's ``render --beauty``
uses) and ``network.py`` (``tools/rugakit/contract/network.py``: the network rules), the compiled shaders as
``shaders/<name>.oso``, ``presets.json`` (every preset resolved over its base) and ``network.json``: the
layering order of the shaders (from their interfaces, ``network.network_order``), so the add-on wires exactly
what the harness and the demo wire without a copy of either. The archive is reproducible (sorted entries, fixed time stamps) and its manifest is checked by
Blender's own extension validator (``bl_pkg/cli/blender_ext.py validate``) unless ``--no-validate``.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import subprocess
import sys
import zipfile

from .. import __version__
from ..contract.command import module_main
from ..contract.info import query
from ..contract.network import network_order
from ..contract.presets import load_presets
from ..io.atomic import atomic_output
from ..site.bpyenv import bpy_package_dir
from ..site.errors import RugaError
from ..site.paths import REPO_ROOT, SHADER_SOURCE_DIR, available_shaders, build_dir, resolve_shader

ADDON_SOURCE = os.path.join(REPO_ROOT, "addon", "ruga_blender")
#: shared with rugakit (the harness): packed as the add-on module ``wiring.py``
WIRING_SOURCE = os.path.join(REPO_ROOT, "tools", "rugakit", "contract", "wiring.py")
#: shared with rugakit (the network rules): packed as the add-on module ``network.py``
NETWORK_SOURCE = os.path.join(REPO_ROOT, "tools", "rugakit", "contract", "network.py")
#: the add-on modules that are rugakit's own files, packed as they are (add-on name -> source)
SHARED_SOURCES = {"wiring.py": WIRING_SOURCE, "network.py": NETWORK_SOURCE}
_EPOCH = (1980, 1, 1, 0, 0, 0)


def network_json(shaders: list[str]) -> dict:
    """What the add-on needs to wire the network (see the module doc)."""
    infos = network_order([query(s) for s in shaders])
    return {"about": "Written by tools/ruga addon (rugakit.emit.addon) from the shaders' interfaces and "
                     "rugakit.contract.network (shipped as network.py): do not edit.",
            "order": [i["name"] for i in infos]}


def _manifest_version(path: str) -> str:
    with open(path, encoding="utf-8") as fh:
        m = re.search(r'^version\s*=\s*"([^"]+)"', fh.read(), re.M)
    if not m:
        raise RugaError(f"{path}: no version field")
    return m.group(1)


def validator() -> str:
    hits = glob.glob(os.path.join(bpy_package_dir(), "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py"))
    if not hits:
        raise RugaError("Blender's extension validator (bl_pkg/cli/blender_ext.py) is not in this bpy")
    return sorted(hits)[-1]


def validate(zip_path: str) -> str:
    proc = subprocess.run([sys.executable, validator(), "validate", zip_path], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RugaError(f"{zip_path}: Blender's extension validator rejects it: "
                        f"{(proc.stdout + proc.stderr).strip()}")
    return proc.stdout.strip()


def build_zip(out: str, shaders: list[str], presets: str) -> list[str]:
    """Write the add-on zip; returns the archive's entries."""
    manifest = os.path.join(ADDON_SOURCE, "blender_manifest.toml")
    if not os.path.isfile(manifest):
        raise RugaError(f"{manifest}: missing")
    if _manifest_version(manifest) != __version__:
        raise RugaError(f"{manifest}: version {_manifest_version(manifest)} differs from Ruga's {__version__}")
    entries: dict[str, bytes] = {}
    for root, dirs, files in os.walk(ADDON_SOURCE):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
        for f in files:
            if f.endswith((".pyc", ".zip")) or f.startswith("."):
                continue
            full = os.path.join(root, f)
            with open(full, "rb") as fh:
                entries[os.path.relpath(full, ADDON_SOURCE).replace(os.sep, "/")] = fh.read()
    for name, source in SHARED_SOURCES.items():
        if name in entries:
            raise RugaError(f"{ADDON_SOURCE}/{name}: the add-on's {name} is {source}; remove the copy")
        with open(source, "rb") as fh:
            entries[name] = fh.read()
    for s in shaders:
        path = resolve_shader(s)
        with open(path, "rb") as fh:
            entries[f"shaders/{os.path.basename(path)}"] = fh.read()
    resolved = {"about": "Written by tools/ruga addon from shaders/presets.json, every preset resolved over its "
                         "base (rugakit.contract.presets.load_presets): do not edit.", "presets": load_presets(presets)}
    entries["presets.json"] = (json.dumps(resolved, indent=1) + "\n").encode()
    entries["network.json"] = (json.dumps(network_json(shaders), indent=1) + "\n").encode()
    with atomic_output(out) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(entries):
                info = zipfile.ZipInfo(name, _EPOCH)
                info.external_attr = 0o644 << 16
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, entries[name])
    return sorted(entries)


def build_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.description = "Build the Blender add-on zip (add-on, compiled shaders, presets, wiring contract)."
    p.add_argument("shaders", nargs="*", help="shader names or .oso paths (default: every shader built)")
    p.add_argument("-o", "--output", default=None, help="the zip (default: <build>/ruga_blender.zip)")
    p.add_argument("--presets", default=os.path.join(SHADER_SOURCE_DIR, "presets.json"), help="presets file")
    p.add_argument("--no-validate", action="store_true", help="skip Blender's extension validator")
    return p


def run(args: argparse.Namespace) -> int:
    shaders = args.shaders or available_shaders()
    if not shaders:
        raise RugaError("no shaders built yet: run 'cmake --build build'")
    out = os.path.abspath(args.output or os.path.join(build_dir(), "ruga_blender.zip"))
    names = build_zip(out, shaders, args.presets)
    print(f"wrote {out} ({len(names)} files: {', '.join(names)})")
    if not args.no_validate:
        print(validate(out))
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m rugakit.emit.addon`` (what ``tools/ruga addon`` runs)."""
    return module_main("addon", build_parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
