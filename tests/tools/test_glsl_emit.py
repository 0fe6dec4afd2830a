# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""emit.glsl's preprocessing of OSL text into GLSL (cpp with ruga/glsl/prelude.h): the prelude's mappings, the
string literals that become 0, and the ones it refuses; array initializers as constructors; OSL's vector noise
by its arguments."""

from __future__ import annotations

import shutil

import pytest

from rugakit.emit.glsl import preprocess
from rugakit.site.errors import RugaError

pytestmark = pytest.mark.skipif(shutil.which("cpp") is None, reason="no C preprocessor (Debian package cpp)")


def test_osl_types_and_builtins_map_onto_glsl():
    code = preprocess('#include "ruga/core/hash.h"\n'
                      "void f(point p, output vector v, output float d) { v = Dx(p); d = fabs(atan2(p[1], p[0])); }\n",
                      "probe")
    assert "void f(vec3 p, inout vec3 v, inout float d)" in code
    assert "dFdx(p)" in code and "abs(atan(p[1], p[0]))" in code
    assert "int ruga_hash(int x)" in code  # the headers come in expanded, each inside its include guard
    assert "#include" not in code
    assert "#ifndef RUGA_GLSL_ONCE_RUGA_CORE_HASH_H\n#define RUGA_GLSL_ONCE_RUGA_CORE_HASH_H\n" in code
    defines = [line for line in code.splitlines() if line.startswith("#define")]
    assert defines and all(line.startswith("#define RUGA_GLSL_ONCE_") for line in defines)
    assert code.count("#ifndef") == code.count("#endif")


def test_strings_passed_along_become_zero_and_enums_their_index():
    code = preprocess('#include "ruga/host/setup.h"\n'
                      'int g(string mode) { warning("%s: dropped", "shader"); '
                      'return ruga_enum("shader", "mode", mode, "a", "b", "", "", ""); }\n', "probe")
    assert '"' not in code
    assert "int g(int mode) { ; return (mode); }" in code


def test_a_compared_string_is_refused():
    with pytest.raises(RugaError, match="string literal is compared"):
        preprocess('int h(string s) { return s == "x"; }\n', "probe")


def test_braced_array_initializers_become_constructors():
    code = preprocess("float f() { float w[3] = { 5.0, max(1.0, 2.0), 5.0 }; return w[1]; }\n", "probe")
    assert "float w[3] = float[3](5.0, max(1.0, 2.0), 5.0);" in code


def test_noise_picks_the_dimension_by_its_arguments():
    code = preprocess('vector f(point p, float x) { vector a = noise("perlin", p, x); vector b = noise("snoise", p); '
                      'vector c = noise("snoise", x, x); return a + b + c; }\n', "probe")
    assert "ruga_osl_perlin(p, x)" in code and "ruga_osl_perlin(p)" in code and "ruga_osl_perlin(x, x)" in code
    for signature in ("vec3 ruga_osl_perlin(vec3 p, float t)", "vec3 ruga_osl_perlin(vec3 p)",
                      "vec3 ruga_osl_perlin(float x, float y)"):
        assert signature in code
