# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""``ruga oslc``: a real upstream ``oslc`` when there is one, else an oslc-compatible front end to the OSL
compiler embedded in PyPI ``bpy``.

A real oslc (``RUGA_OSLC``, the build's upstream OSL, or ``oslc`` on PATH: :mod:`rugakit.site.toolchain`) gets the
command line unchanged. ``--embedded`` (first argument) always uses the embedded compiler; the build passes it
so the shaders Cycles loads stay compiled by Cycles' own OSL unless ``RUGA_OSLC`` is configured.

``_cycles.osl_compile(src, dst)`` is a real oslc (OSL 1.14) but takes no options of its own: it adds only
``-I <cycles shader dir>`` (where ``stdosl.h`` lives). This front end gives it the oslc command line a build
system expects:

- ``-I DIR`` / ``-D NAME[=VAL]`` / ``-U NAME``: quoted and angled ``#include`` directives that resolve in the
  includer's directory or an ``-I`` directory are inlined before compiling, each wrapped in ``#line`` markers so
  the compiler's messages name the original file and line. Each header is inlined once (all of Ruga's headers
  are guarded, so include-once is what the preprocessor would do). Includes that resolve nowhere
  (``stdosl.h``) are left for the compiler. Defines become ``#define`` lines ahead of ``#line 1``.
- ``-o OUT``: the .oso is compiled to a temporary file beside OUT and renamed, so a failed compile never leaves
  a partial or stale output.
- ``-MMD``/``-MD``, ``-MF FILE``, ``-MT TARGET``: a Make-style dependency file listing every inlined header,
  which CMake's ``DEPFILE`` consumes for real header dependencies.
- Messages are printed as ``file:line: error|warning: text``; ``-Werror`` turns warnings into a failure,
  ``-w`` hides them. Exit status 0 on success, 1 on a compile error, 2 on a usage error.
- ``-O0/-O1/-O2``, ``-g``, ``-Wall`` are accepted for compatibility (the embedded compiler always optimises
  with -O2 and always reports warnings).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field

from ..io.atomic import atomic_output
from ..site.bpyenv import ensure_bpy_site
from ..site.errors import RugaError
from ..site.fdio import captured_fds
from ..site.toolchain import find_tool

_INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^">]+)[">]')
_PRAGMA_ONCE_RE = re.compile(r"^\s*#\s*pragma\s+once\b")
_MESSAGE_RE = re.compile(r"^(ERROR|WARNING|INFO):\s*(.*)$")


@dataclass
class Flattened:
    """The result of inlining a shader's includes."""

    text: str
    dependencies: list[str] = field(default_factory=list)


def _display_path(path: str) -> str:
    """A path as messages show it: relative to the current directory when inside it."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def flatten(source: str, include_dirs: list[str], defines: list[str], undefines: list[str]) -> Flattened:
    """Inline the includes of ``source`` that resolve in its directory or ``include_dirs``."""
    seen: set[str] = set()
    deps: list[str] = []
    out: list[str] = []
    for d in defines:
        name, _, value = d.partition("=")
        if not re.fullmatch(r"[A-Za-z_]\w*(\(.*\))?", name):
            raise RugaError(f"-D {d}: not a valid macro name", exit_code=2)
        out.append(f"#define {name} {value if _ else '1'}")
    for u in undefines:
        out.append(f"#undef {u}")

    def resolve(name: str, quoted: bool, includer_dir: str) -> str | None:
        dirs = ([includer_dir] if quoted else []) + include_dirs
        for d in dirs:
            cand = os.path.join(d, name)
            if os.path.isfile(cand):
                return os.path.realpath(cand)
        return None

    def emit(path: str, shown: str) -> None:
        try:
            with open(path, encoding="utf-8") as fh:
                lines = fh.read().splitlines()
        except OSError as exc:
            raise RugaError(f"{shown}: cannot read: {exc.strerror}") from exc
        except UnicodeDecodeError as exc:
            raise RugaError(f"{shown}: not a text file (invalid UTF-8 at byte {exc.start})") from exc
        out.append(f'#line 1 "{shown}"')
        for lineno, line in enumerate(lines, start=1):
            if _PRAGMA_ONCE_RE.match(line):  # inlining is include-once already; the embedded oslc crashes on it
                out.append("")
                continue
            m = _INCLUDE_RE.match(line)
            target = resolve(m.group(2), m.group(1) == '"', os.path.dirname(path)) if m else None
            if target is None:
                out.append(line)
                continue
            if target not in seen:
                seen.add(target)
                deps.append(target)
                emit(target, _display_path(target))
            out.append(f'#line {lineno + 1} "{shown}"')

    if not os.path.isfile(source):
        raise RugaError(f"{source}: no such file")
    seen.add(os.path.realpath(source))
    emit(os.path.realpath(source), source)
    return Flattened("\n".join(out) + "\n", deps)


def _compile_capturing(src: str, dst: str) -> tuple[bool, list[str]]:
    """Run the embedded compiler with stdout/stderr captured at the file-descriptor level."""
    ensure_bpy_site()
    import bpy  # noqa: F401  (loads _cycles)
    import _cycles  # Blender: loaded when a session starts

    with captured_fds() as lines:
        ok = bool(_cycles.osl_compile(src, dst))
    return ok, lines


def _write_depfile(path: str, target: str, deps: list[str]) -> None:
    def esc(p: str) -> str:
        return p.replace(" ", "\\ ")

    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(f"{esc(target)}: " + " \\\n  ".join(esc(d) for d in deps) + "\n")


def compile_shader(
    source: str,
    output: str | None = None,
    include_dirs: list[str] | None = None,
    defines: list[str] | None = None,
    undefines: list[str] | None = None,
    werror: bool = False,
    quiet_warnings: bool = False,
    depfile: str | None = None,
    dep_target: str | None = None,
    stream=None,
) -> int:
    """Compile ``source`` to ``output``; print messages to ``stream``; return the exit status."""
    stream = stream or sys.stderr
    include_dirs = [os.path.abspath(d) for d in include_dirs or []]
    for d in include_dirs:
        if not os.path.isdir(d):
            print(f"oslc: warning: include directory {d} does not exist", file=stream)
    if output is None:
        output = os.path.splitext(os.path.basename(source))[0] + ".oso"
    flat = flatten(source, include_dirs, defines or [], undefines or [])
    out_dir = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(out_dir):
        raise RugaError(f"{output}: cannot write: directory {out_dir} does not exist")
    with tempfile.TemporaryDirectory(prefix="ruga-oslc-") as tmpdir:
        staged = os.path.join(tmpdir, os.path.basename(source))
        with open(staged, "w", encoding="utf-8") as fh:
            fh.write(flat.text)
        fd, tmp_out = tempfile.mkstemp(prefix="." + os.path.basename(output) + ".", suffix=".tmp", dir=out_dir)
        os.close(fd)
        try:
            ok, lines = _compile_capturing(staged, tmp_out)
            warnings = 0
            for line in lines:
                m = _MESSAGE_RE.match(line)
                body = m.group(2) if m else line
                is_warning = ": warning:" in body
                warnings += is_warning
                if is_warning and quiet_warnings and not werror:
                    continue
                if not body.strip():
                    continue
                print(body, file=stream)
            if ok and werror and warnings:
                print(f"{source}: error: {warnings} warning(s) treated as errors (-Werror)", file=stream)
                ok = False
            if ok and (not os.path.exists(tmp_out) or os.path.getsize(tmp_out) == 0):
                print(f"{source}: error: the compiler reported success but wrote no output", file=stream)
                ok = False
            if not ok:
                return 1
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp_out, 0o666 & ~umask)  # mkstemp made it 0600; give it the mode open() would
            os.replace(tmp_out, output)
        finally:
            if os.path.exists(tmp_out):
                os.unlink(tmp_out)
    if depfile:
        _write_depfile(depfile, dep_target or output, [os.path.abspath(source)] + flat.dependencies)
    return 0


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The oslc-compatible argument parser."""
    p = parser or argparse.ArgumentParser(prog="ruga oslc")
    p.description = "Compile an OSL shader (oslc-compatible front end to the OSL compiler embedded in bpy)."
    p.add_argument("source", help="the .osl file")
    p.add_argument("-o", dest="output", help="output .oso file (default: <source name>.oso in the current directory)")
    p.add_argument("-I", dest="include_dirs", action="append", default=[], metavar="DIR", help="add an include directory")
    p.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME[=VAL]", help="define a macro")
    p.add_argument("-U", dest="undefines", action="append", default=[], metavar="NAME", help="undefine a macro")
    p.add_argument("-Werror", dest="werror", action="store_true", help="treat warnings as errors")
    p.add_argument("-w", dest="quiet_warnings", action="store_true", help="do not print warnings")
    p.add_argument("-Wall", action="store_true", help="accepted for compatibility (warnings are always shown)")
    p.add_argument("-MMD", "-MD", dest="mmd", action="store_true", help="write a dependency file")
    p.add_argument("-MF", dest="depfile", metavar="FILE", help="dependency file name (implies -MMD)")
    p.add_argument("-MT", dest="dep_target", metavar="TARGET", help="target named in the dependency file")
    for opt in ("-O0", "-O1", "-O2", "-g", "-q", "-v"):
        p.add_argument(opt, action="store_true", help=argparse.SUPPRESS)
    return p


def _normalise_argv(argv: list[str]) -> list[str]:
    """Split oslc's glued forms (``-Idir``, ``-DNAME=1``, ``-ofile``) into separate arguments."""
    out: list[str] = []
    for a in argv:
        if len(a) > 2 and a[:2] in ("-I", "-D", "-U", "-o") and a not in ("-MMD",):
            out += [a[:2], a[2:]]
        else:
            out.append(a)
    return out


def run(args: argparse.Namespace) -> int:
    """Entry point used by the CLI."""
    depfile = args.depfile
    if args.mmd and not depfile:
        depfile = os.path.splitext(args.output or os.path.basename(args.source))[0] + ".d"
    return compile_shader(
        args.source,
        args.output,
        args.include_dirs,
        args.defines,
        args.undefines,
        werror=args.werror,
        quiet_warnings=args.quiet_warnings,
        depfile=depfile,
        dep_target=args.dep_target,
    )


def main(argv: list[str]) -> int:
    """Compile with a real oslc when there is one (unless ``--embedded``), else with the embedded compiler."""
    if argv[:1] == ["--embedded"]:
        argv = argv[1:]
    else:
        real = find_tool("oslc")
        if real is not None:
            return subprocess.run([real, *argv]).returncode
    return run(build_parser().parse_args(_normalise_argv(argv)))
