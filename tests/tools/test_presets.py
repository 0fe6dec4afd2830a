# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""shaders/presets.json against the compiled shaders' interfaces, and --preset on the command line."""

from __future__ import annotations

import json
import os

import pytest

from clihelp import ruga
from rugakit.contract.presets import PRESETS_FILE, load_presets, preset_params
from rugakit.site.errors import RugaError

PRESETS = load_presets()
SHADERS = sorted({k for p in PRESETS.values() for k in p if k.startswith("ruga_")})


def _interface(shader):
    proc = ruga("info", "--json", shader)
    assert proc.returncode == 0, proc.stderr
    return {p["name"]: p for p in json.loads(proc.stdout) if not p["output"]}


@pytest.mark.parametrize("shader", SHADERS)
def test_defaults_are_the_skin_preset(shader):
    iface = _interface(shader)
    for name, value in PRESETS["skin"].get(shader, {}).items():
        default = iface[name]["default"]
        assert default == pytest.approx(value), f"{shader}.{name}: default {default} but skin preset {value}"


@pytest.mark.parametrize("prefix, preset", [("region_", "skin_eyes"), ("region2_", "skin_cheek")])
def test_region_defaults_are_the_region_presets(prefix, preset):
    """ruga_wrinkles' Region and Region 2 materials default to the skin_eyes and skin_cheek presets' (their help
    says so; the add-on and USD materials use the defaults)."""
    iface = _interface("ruga_wrinkles")
    for key in ("film_thickness", "stiffness_ratio", "bandwidth", "crest_length"):
        default = iface[prefix + key]["default"]
        assert default == pytest.approx(PRESETS[preset]["ruga_wrinkles"][key]), (prefix + key, default)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_presets_name_real_parameters_within_range(preset):
    assert PRESETS[preset].get("description"), f"preset {preset} has no description"
    for shader in SHADERS:
        iface = _interface(shader)
        for name, value in PRESETS[preset].get(shader, {}).items():
            assert name in iface, f"preset {preset}: {shader} has no parameter {name}"
            md = iface[name]["metadata"]
            if isinstance(value, (int, float)) and "min" in md:
                assert md["min"] <= value <= md["max"], f"preset {preset}: {shader}.{name} = {value} out of range"
            if md.get("widget") == "popup":
                assert value in md["options"].split("|"), f"preset {preset}: {shader}.{name} = {value!r}"


def test_unknown_preset_and_broken_file(tmp_path):
    with pytest.raises(RugaError, match="unknown preset 'nope'"):
        preset_params("ruga_wrinkles", "nope")
    bad = tmp_path / "p.json"
    bad.write_text("{ not json")
    with pytest.raises(RugaError, match="not valid JSON"):
        load_presets(str(bad))
    assert os.path.isfile(PRESETS_FILE)


def test_preset_applies_and_param_overrides(tmp_path):
    outs = {}
    for name, extra in (("skin", []), ("leather", []), ("leather_override", ["--param", "omega=250", "--param", "rho=0.0003",
                                                                               "--param", "bandwidth=1.5"])):
        preset = "leather" if name.startswith("leather") else "skin"
        out = tmp_path / f"{name}.exr"
        proc = ruga("bake", "plane_uniaxial_compress", "--shader", "ruga_wrinkles", "--res", "32", "--preset", preset,
                    *extra, "-o", f"height={out}")
        assert proc.returncode == 0, proc.stderr
        from rugakit.io.exr import read_exr

        outs[name] = read_exr(str(out))
    assert not (outs["skin"] == outs["leather"]).all(), "the preset changed nothing"
    # leather with omega/rho overridden keeps leather's other parameters: it differs from both
    assert not (outs["leather_override"] == outs["leather"]).all()
    import OpenImageIO as oiio

    spec = oiio.ImageInput.open(str(tmp_path / "leather_override.exr")).spec()
    params = json.loads(spec.getattribute("ruga:params"))
    assert params["omega"] == 250 and params["rho"] == 0.0003 and params["response_gamma"] == 0.7


def _write(tmp_path, presets):
    path = tmp_path / "presets.json"
    path.write_text(json.dumps({"presets": presets}))
    return str(path)


def test_base_inheritance(tmp_path):
    """A preset over its base: a block is overridden key by key, text whole, through a chain of bases; a missing
    base or a cycle is refused by name."""
    path = _write(tmp_path, {
        "a": {"description": "A", "sources": "S", "ruga_wrinkles": {"rho": 1, "omega": 2}, "material": {"roughness": 0.4}},
        "b": {"base": "a", "description": "B", "ruga_wrinkles": {"omega": 3}},
        "c": {"base": "b", "material": {"metallic": 1}}})
    p = load_presets(path)
    assert p["b"] == {"base": "a", "description": "B", "sources": "S", "ruga_wrinkles": {"rho": 1, "omega": 3},
                      "material": {"roughness": 0.4}}
    assert p["c"]["ruga_wrinkles"] == {"rho": 1, "omega": 3} and p["c"]["description"] == "B"
    assert p["c"]["material"] == {"roughness": 0.4, "metallic": 1} and p["a"]["material"] == {"roughness": 0.4}
    with pytest.raises(RugaError, match="preset 'x': unknown base 'nope'"):
        load_presets(_write(tmp_path, {"x": {"base": "nope"}}))
    with pytest.raises(RugaError, match="inherits from itself: x -> y -> x"):
        load_presets(_write(tmp_path, {"x": {"base": "y"}, "y": {"base": "x"}}))


def test_region_presets_write_only_what_differs_from_skin():
    """The region presets are "base": "skin" and repeat none of its values (so a change to skin's shared blocks
    reaches them); each still resolves to a full preset."""
    with open(PRESETS_FILE, encoding="utf-8") as fh:
        raw = json.load(fh)["presets"]
    for name in ("skin_elbow", "skin_forehead", "skin_eyes", "skin_cheek"):
        assert raw[name].get("base") == "skin", name
        for block, values in raw[name].items():
            if isinstance(values, dict):
                repeated = {k for k, v in values.items() if raw["skin"].get(block, {}).get(k) == v}
                assert not repeated, f"{name}.{block} repeats skin's {sorted(repeated)}"
        assert set(PRESETS["skin"]) - {"base"} <= set(PRESETS[name]), name
