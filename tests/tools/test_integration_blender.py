# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The Blender add-on, headless: build the zip, install it into a fresh user folder, run its operators on the
bent elbow (a shape key), build the preset material and render it with Cycles OSL."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from clihelp import REPO
from rugakit.contract.presets import load_presets

TOOLS = os.path.join(REPO, "tools")

MESH_HELPER = r'''
def shape_keyed_mesh(name, rest_md, posed_md, key_name):
    """A Blender mesh of rest_md's topology and points, its UV map "UVMap", posed_md's points as a shape key."""
    me = bpy.data.meshes.new(name)
    rest = rest_md.rest.astype(np.float32)
    me.vertices.add(len(rest)); me.vertices.foreach_set("co", rest.ravel())
    me.loops.add(len(rest_md.face_indices)); me.loops.foreach_set("vertex_index", rest_md.face_indices.astype(np.int32))
    counts = rest_md.face_counts.astype(np.int32)
    me.polygons.add(len(counts))
    me.polygons.foreach_set("loop_start", np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32))
    me.polygons.foreach_set("loop_total", counts)
    uv = me.uv_layers.new(name="UVMap")
    uv.data.foreach_set("uv", rest_md.st[rest_md.st_indices].astype(np.float32).ravel())
    me.update(calc_edges=True)
    for p in me.polygons:
        p.use_smooth = True
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    ob.shape_key_add(name="Basis")
    key = ob.shape_key_add(name=key_name)
    key.data.foreach_set("co", posed_md.points.astype(np.float32).ravel())
    return me, ob, key, rest


def small_renderer(sc, work, width, height):
    """Fixed small renders (8 samples, no denoising, seed 0, 2 threads, Standard view) as linear RGB arrays."""
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = width, height, 100
    sc.cycles.samples, sc.cycles.use_denoising, sc.cycles.seed = 8, False, 0
    sc.render.threads_mode, sc.render.threads = "FIXED", 2
    sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "OPEN_EXR"

    def render(name):
        path = os.path.join(work, name + ".exr")
        sc.render.filepath = path
        with silenced():
            bpy.ops.render.render(write_still=True)
        import OpenImageIO as oiio
        img = oiio.ImageInput.open(path); px = img.read_image(format=oiio.FLOAT); img.close()
        return np.asarray(px)[..., :3]
    return render
'''

SCRIPT = r'''
import json, os, sys
sys.path.insert(0, os.environ["RUGA_TOOLS"])
from rugakit.site.bpyenv import ensure_bpy_site
ensure_bpy_site()
import numpy as np
from rugakit.site.fdio import silenced
with silenced():
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
from mathutils import Matrix, Vector
from rugakit.io.usdmesh import read_stage
# MESH_HELPER

out = {}
zip_path, work = sys.argv[1], sys.argv[2]
with silenced():
    res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
out["install"] = sorted(res)
out["addons"] = [a.module for a in bpy.context.preferences.addons if "ruga" in a.module]
import importlib
core = importlib.import_module(out["addons"][0] + ".core")
out["addon_dir"] = core.ADDON_DIR

# the bent elbow as a mesh with a Basis (rest) and a "bent" shape key; its UV map is not named st
scene = os.path.join(os.environ["RUGA_REPO"], "scenes", "elbow_cage.usda")
bent = read_stage(scene, frame=25).meshes[0]
me, ob, key, rest = shape_keyed_mesh("elbow", bent, bent, "bent")
sc = bpy.context.scene
key.value = 1.0

def attr(name):
    a = me.attributes[name]
    v = np.empty(len(a.data) * 3, np.float32); a.data.foreach_get("vector", v)
    return v.reshape(-1, 3)

# rest pose from the current (bent) pose, then from the Basis
assert bpy.ops.ruga.store_rest_pose(source="EVALUATED") == {"FINISHED"}
out["evaluated_err"] = float(np.abs(attr("Pref") - bent.points).max())
assert bpy.ops.ruga.store_rest_pose(source="BASIS") == {"FINISHED"}
out["basis_err"] = float(np.abs(attr("Pref") - rest).max())
out["pref_domain"] = me.attributes["Pref"].domain

# one-click preset material; the device is the user's (GPU stays GPU), OSL is switched on
sc.render.engine = "BLENDER_WORKBENCH"  # the operator switches to Cycles OSL
sc.cycles.device = "GPU"
assert bpy.ops.ruga.preset_material(preset="skin") == {"FINISHED"}
out["device_after"] = sc.cycles.device
out["gpu_warning"] = core.setup_cycles_osl(sc)
sc.cycles.device = "CPU"
out["cpu_warning"] = core.setup_cycles_osl(sc)
mat = ob.active_material
nt = mat.node_tree
out["engine"], out["osl"] = sc.render.engine, bool(sc.cycles.shading_system)
scripts = [n for n in nt.nodes if n.bl_idname == "ShaderNodeScript"]
out["scripts"] = [n.name for n in scripts]
out["script_paths"] = [n.filepath for n in scripts]
links = [(l.from_node.bl_idname, l.from_node.name, l.from_socket.identifier, l.to_node.bl_idname, l.to_node.name,
          l.to_socket.identifier) for l in nt.links]
out["links"] = links
attr_nodes = [n for n in nt.nodes if n.bl_idname == "ShaderNodeAttribute"]
uv_nodes = [n for n in nt.nodes if n.bl_idname == "ShaderNodeUVMap"]
out["attribute_name"] = attr_nodes[0].attribute_name
out["uv_map"] = uv_nodes[0].uv_map
presets = json.load(open(os.path.join(core.ADDON_DIR, "presets.json")))["presets"]["skin"]
out["preset_ok"] = all(abs(float(scripts[[s.name for s in scripts].index(sh)].inputs[k].default_value) - float(v))
                       < 1e-6 * max(1.0, abs(float(v)))  # socket values are float32
                       for sh, block in presets.items() if sh.startswith("ruga_")
                       for k, v in block.items() if isinstance(v, (int, float)))

# relink: a node pointing elsewhere is pointed back at the add-on's copy
scripts[0].filepath = "/nowhere/" + os.path.basename(scripts[0].filepath)
bpy.ops.ruga.relink_shaders()
out["relinked"] = scripts[0].filepath

# a close-up camera on the inside of the bend (compressed: where the folds are), lights, a small render
dg = bpy.context.evaluated_depsgraph_get()
ev = ob.evaluated_get(dg).to_mesh()
pos = np.empty(len(ev.vertices) * 3, np.float32); ev.vertices.foreach_get("co", pos); pos = pos.reshape(-1, 3)
nrm = np.empty(len(ev.vertices) * 3, np.float32); ev.vertices.foreach_get("normal", nrm); nrm = nrm.reshape(-1, 3)
ob.evaluated_get(dg).to_mesh_clear()
inner = (rest[:, 0] > 0.035) & (np.abs(rest[:, 2]) < 0.03)  # rest angle ~0: the inside of the bend
target = Vector(pos[inner].mean(0).tolist())
n = Vector(nrm[inner].mean(0).tolist()).normalized()
cd = bpy.data.cameras.new("cam"); co = bpy.data.objects.new("cam", cd); sc.collection.objects.link(co); sc.camera = co
co.location = target + 0.12 * n
co.rotation_euler = (target - co.location).to_track_quat("-Z", "Y").to_euler()
cd.lens, cd.sensor_width, cd.clip_start, cd.clip_end = 50.0, 36.0, 0.001, 10.0
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN")); sc.collection.objects.link(sun)
sun.data.energy = 3.0
sun.rotation_euler = (-n + Vector((0.0, 0.0, -0.8))).to_track_quat("-Z", "Y").to_euler()  # grazing light
world = bpy.data.worlds.new("w"); world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.3
sc.world = world
W, H = 96, 96
render = small_renderer(sc, work, W, H)

full = render("full")
bsdf = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
bump_link = [l for l in nt.links if l.to_node == bsdf and l.to_socket.name == "Normal"][0]
src = bump_link.from_socket
nt.links.remove(bump_link)
plain = render("plain")
nt.links.new(src, bsdf.inputs["Normal"])
me.attributes.remove(me.attributes["Pref"])
no_pref = render("no_pref")
# without Pref the bump normal is the plain N: unlinking it changes nothing (roughness links stay in both)
bump_link = [l for l in nt.links if l.to_node == bsdf and l.to_socket.name == "Normal"][0]
nt.links.remove(bump_link)
no_pref_flat = render("no_pref_flat")
nt.links.new(src, bsdf.inputs["Normal"])
# Blender's own rest attribute: Add Rest Position on, no Pref: the preset binds rest_position and wrinkles as with Pref
ob.add_rest_position_attribute = True
assert bpy.ops.ruga.preset_material(preset="skin", rest_fallback="NONE") == {"FINISHED"}
nt = ob.active_material.node_tree
out["blender_rest_attr"] = [n.attribute_name for n in nt.nodes if n.bl_idname == "ShaderNodeAttribute"]
blender_rest = render("blender_rest")
out["blender_rest_vs_full"] = float(np.abs(blender_rest - full).mean())
ob.add_rest_position_attribute = False
# a rest pose under a custom name is bound by that name; __Pref is found by itself; BLENDER turns Add Rest Position on
a = me.attributes.new("MyRest", "FLOAT_VECTOR", "POINT"); a.data.foreach_set("vector", rest.ravel())
assert bpy.ops.ruga.preset_material(preset="skin", rest_attribute="MyRest") == {"FINISHED"}
out["custom_attr"] = [n.attribute_name for n in ob.active_material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"]
me.attributes.remove(me.attributes["MyRest"])
a = me.attributes.new("__Pref", "FLOAT_VECTOR", "POINT"); a.data.foreach_set("vector", rest.ravel())
assert bpy.ops.ruga.preset_material(preset="skin") == {"FINISHED"}
out["dunder_attr"] = [n.attribute_name for n in ob.active_material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"]
me.attributes.remove(me.attributes["__Pref"])
assert bpy.ops.ruga.preset_material(preset="skin", rest_fallback="BLENDER") == {"FINISHED"}
out["blender_fallback"] = (bool(ob.add_rest_position_attribute),
    [n.attribute_name for n in ob.active_material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"])
ob.add_rest_position_attribute = False
out["coverage"] = float((full.sum(-1) > 0.02).mean())
out["full_mean"] = float(full.mean())
out["bump_effect"] = float(np.abs(full - plain).mean())
out["no_pref_effect"] = float(np.abs(no_pref - no_pref_flat).mean())
out["bump_effect_p99"] = float(np.quantile(np.abs(full - plain).max(-1), 0.99))
def anisotropy(img):  # |d/dy| over |d/dx| of the luminance in the middle of the frame (on the cylinder)
    c = img.mean(-1)[H // 8:-H // 8, W // 3:-W // 3]
    return float(np.abs(np.diff(c, axis=0)).mean() / max(np.abs(np.diff(c, axis=1)).mean(), 1e-9))
out["anisotropy_full"], out["anisotropy_plain"] = anisotropy(full), anisotropy(plain)

# Subdivision Surface: at the rest pose the stored Pref must follow the smoothed surface
key.value = 0.0
sub = ob.modifiers.new("Subdivision", "SUBSURF")
sub.levels = sub.render_levels = 1
def pref_vs_p():
    dg = bpy.context.evaluated_depsgraph_get(); dg.update()
    ev = ob.evaluated_get(dg).to_mesh()
    p = np.empty(len(ev.vertices) * 3, np.float32); ev.vertices.foreach_get("co", p)
    q = np.empty(len(ev.vertices) * 3, np.float32); ev.attributes["Pref"].data.foreach_get("vector", q)
    ob.evaluated_get(dg).to_mesh_clear()
    return len(p) // 3, float(np.abs(p - q).max())
assert bpy.ops.ruga.store_rest_pose(source="BASIS", follow_subdivision=False) == {"FINISHED"}
out["subdiv_plain"] = pref_vs_p()
assert bpy.ops.ruga.store_rest_pose(source="BASIS") == {"FINISHED"}
out["subdiv_follow"] = pref_vs_p()
out["rest_object"] = [o.name for o in bpy.data.objects if o.name.endswith(".ruga_rest")]
key.value = 1.0
out["subdiv_follow_bent"] = pref_vs_p()

# the same preset through the harness (what tools/ruga render --beauty builds): the same wiring, link for link
def wiring_of(nt):
    def who(n):
        return os.path.splitext(os.path.basename(n.filepath))[0] if n.bl_idname == "ShaderNodeScript" else n.bl_idname
    links = sorted({(who(l.from_node), l.from_socket.identifier, who(l.to_node), l.to_socket.identifier) for l in nt.links})
    maths = sorted((n.operation, n.use_clamp, round(n.inputs[1].default_value, 6)) for n in nt.nodes if n.bl_idname == "ShaderNodeMath")
    return links, maths
addon_wiring = wiring_of(mat.node_tree)
from rugakit.render.harness import Session
from rugakit.contract.interface import ShaderInterface
from rugakit.contract.presets import load_presets, preset_params
session = Session(threads=2)
layers = []
for name in ("ruga_wrinkles", "ruga_microstructure"):
    iface = ShaderInterface.load(name)
    layers.append((iface, {k: iface.coerce(k, v) for k, v in preset_params(name, "skin").items()}))
session.set_beauty(layers, dict(load_presets()["skin"].get("material", {})))
out["addon_wiring"], out["harness_wiring"] = addon_wiring, wiring_of(session.material.node_tree)
print("RESULT " + json.dumps(out))
'''


def _addon_build(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=TOOLS)
    return subprocess.run([sys.executable, "-m", "rugakit.emit.addon", *args], capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def addon_zip(tmp_path_factory) -> str:
    out = str(tmp_path_factory.mktemp("addon") / "ruga_blender.zip")
    proc = _addon_build("-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "Success parsing TOML" in proc.stdout  # Blender's own extension validator
    return out


def test_zip_contents(addon_zip, repo):
    from rugakit.site.paths import available_shaders

    with zipfile.ZipFile(addon_zip) as zf:
        names = set(zf.namelist())
        net = json.loads(zf.read("network.json"))
        presets = json.loads(zf.read("presets.json"))
    assert {"blender_manifest.toml", "__init__.py", "core.py", "wiring.py", "network.py", "presets.json",
            "network.json"} <= names
    with zipfile.ZipFile(addon_zip) as zf:  # the harness's wiring module and network rules, not copies that could drift
        assert zf.read("wiring.py") == open(os.path.join(repo, "tools", "rugakit", "contract", "wiring.py"), "rb").read()
        assert zf.read("network.py") == open(os.path.join(repo, "tools", "rugakit", "contract", "network.py"),
                                             "rb").read()
    assert {f"shaders/{s}.oso" for s in available_shaders()} <= names
    assert net["order"] == ["ruga_wrinklemaps", "ruga_wrinkles", "ruga_microstructure"]  # maps under folds under micro
    # every preset resolved over its base, so the add-on needs no inheritance rules of its own
    assert presets["presets"] == load_presets(os.path.join(repo, "shaders", "presets.json"))
    assert presets["presets"]["skin_eyes"]["material"] == presets["presets"]["skin"]["material"]
    # the CMake target `addon` (part of ALL) built the same archive into the build tree
    built = os.path.join(os.environ.get("RUGA_BUILD_DIR") or os.path.join(repo, "build"), "ruga_blender.zip")
    assert os.path.isfile(built), "build/ruga_blender.zip missing: the 'addon' target did not run"
    with zipfile.ZipFile(built) as zf:
        assert set(zf.namelist()) == names


def test_reproducible(addon_zip, tmp_path):
    again = str(tmp_path / "again.zip")
    assert _addon_build("-o", again, "--no-validate").returncode == 0
    assert open(again, "rb").read() == open(addon_zip, "rb").read()


def test_install_operators_and_render(addon_zip, tmp_path):
    user = tmp_path / "user"
    user.mkdir()
    script = tmp_path / "drive.py"
    script.write_text(SCRIPT.replace("# MESH_HELPER", MESH_HELPER))
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(user), RUGA_TOOLS=TOOLS, RUGA_REPO=REPO)
    proc = subprocess.run([sys.executable, str(script), addon_zip, str(tmp_path)], capture_output=True, text=True,
                          env=env, timeout=300)
    lines = [l for l in proc.stdout.splitlines() if l.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    r = json.loads(lines[-1][7:])
    # installed as an extension into the temporary user folder, enabled
    assert r["install"] == ["FINISHED"] and r["addons"] == ["bl_ext.user_default.ruga_blender"]
    assert r["addon_dir"].startswith(str(user))
    # rest pose operator: Basis shape key and current pose, as a point attribute
    assert r["basis_err"] == 0.0 and r["evaluated_err"] < 1e-6 and r["pref_domain"] == "POINT"
    # the material: both shaders, in layering order, from the installed add-on; OSL switched on
    assert r["scripts"] == ["ruga_wrinkles", "ruga_microstructure"]
    assert all(p.startswith(r["addon_dir"]) for p in r["script_paths"])
    assert r["engine"] == "CYCLES" and r["osl"]
    assert r["attribute_name"] == "Pref" and r["uv_map"] == "UVMap"
    # (from node, socket, to node, socket): Script nodes by name, other nodes by type
    links = {(l[1] if l[0] == "ShaderNodeScript" else l[0], l[2], l[4] if l[3] == "ShaderNodeScript" else l[3], l[5])
             for l in r["links"]}
    for shader in ("ruga_wrinkles", "ruga_microstructure"):
        assert ("ShaderNodeAttribute", "Vector", shader, "Pref") in links
        assert ("ShaderNodeUVMap", "UV", shader, "st") in links
    from rugakit.contract.network import LAYER_LINKS
    from rugakit.contract.interface import ShaderInterface

    micro, wrinkles = ShaderInterface.load("ruga_microstructure"), ShaderInterface.load("ruga_wrinkles")
    for inp, out in LAYER_LINKS.items():  # every link the two layers' interfaces allow
        if inp in micro.inputs and out in wrinkles.outputs:
            assert ("ruga_wrinkles", out, "ruga_microstructure", inp) in links
    assert ("ruga_microstructure", "bump_normal", "ShaderNodeBsdfPrincipled", "Normal") in links
    # bump-to-roughness, as render --beauty wires it (docs/b2r.md: Anisotropic = anisotropy / 0.9, clamped)
    assert ("ruga_microstructure", "roughness", "ShaderNodeBsdfPrincipled", "Roughness") in links
    assert ("ruga_microstructure", "anisotropy", "ShaderNodeMath", "Value") in links
    assert ("ShaderNodeMath", "Value", "ShaderNodeBsdfPrincipled", "Anisotropic") in links
    assert ("ruga_microstructure", "aniso_direction", "ShaderNodeBsdfPrincipled", "Tangent") in links
    # ... and identical, link for link, to what the harness builds for the same preset
    assert r["addon_wiring"] == r["harness_wiring"], (r["addon_wiring"], r["harness_wiring"])
    assert r["addon_wiring"][1] == [["DIVIDE", True, 0.9]]
    # the device is left as the user set it; OSL on a GPU without OptiX is reported, on the CPU nothing is
    assert r["device_after"] == "GPU" and r["cpu_warning"] == []
    assert len(r["gpu_warning"]) == 1 and "OptiX" in r["gpu_warning"][0], r["gpu_warning"]
    # rest pose names: Blender's rest_position (Add Rest Position), a custom name, __Pref, the BLENDER fallback
    assert r["blender_rest_attr"] == ["rest_position"] and r["custom_attr"] == ["MyRest"], r
    assert r["dunder_attr"] == ["__Pref"] and r["blender_fallback"] == [True, ["rest_position"]], r
    # bound to Blender's rest_position the render equals the one bound to Pref (both hold the Basis pose)
    assert r["blender_rest_vs_full"] < 0.1 * r["bump_effect"], {k: v for k, v in r.items() if "vs" in k or "effect" in k}
    assert r["preset_ok"]
    assert r["relinked"].startswith(r["addon_dir"])
    # the render (a close-up of the inside of the bend): the arm fills the frame and is lit; the Ruga bump
    # changes it; without the Pref attribute it does not (no strain, no wrinkles: the documented fallback)
    assert r["coverage"] > 0.2 and r["full_mean"] > 0.02
    assert r["bump_effect"] > 1e-3 and r["bump_effect_p99"] > 0.02, r
    assert r["no_pref_effect"] < 0.1 * r["bump_effect"], r
    # the folds run around the arm (across the compression, which is along the arm, vertical in the frame):
    # the image varies much faster vertically than horizontally with the Ruga bump, not without it
    assert r["anisotropy_full"] > 1.8 and r["anisotropy_plain"] < 1.3, r
    # with a Subdivision Surface modifier: a plain attribute disagrees with the smoothed surface at rest (false
    # strain); the subdivision-following rest pose (hidden rest copy + Geometry Nodes) agrees with it exactly,
    # vertex for vertex, and still holds the rest (not the bent) pose when the mesh bends
    n_plain, err_plain = r["subdiv_plain"]
    n_follow, err_follow = r["subdiv_follow"]
    assert n_plain == n_follow > 5000 and err_plain > 1e-4 and err_follow < 1e-6, r
    assert r["rest_object"] == ["elbow.ruga_rest"] and r["subdiv_follow_bent"][1] > 0.01, r


# ----------------------------------------------------------------------------- a real asset: the ICT-FaceKit head
ICT_FACE = os.path.join(REPO, "data", "ict_face", "ict_face_expressions.usdc")

#: The start of the face scripts: bpy's site, an empty scene, the add-on installed from argv[1]; then
#: work = argv[2], asset = argv[3]. MESH_HELPER / small_renderer are pasted in where "# MESH_HELPER" stands.
FACE_PREAMBLE = r'''
import json, os, sys
sys.path.insert(0, os.environ["RUGA_TOOLS"])
from rugakit.site.bpyenv import ensure_bpy_site
ensure_bpy_site()
import numpy as np
from rugakit.site.fdio import silenced
with silenced():
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
# MESH_HELPER
zip_path, work, asset = sys.argv[1], sys.argv[2], sys.argv[3]
with silenced():
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
'''

FACE_SCRIPT = FACE_PREAMBLE + r'''
from mathutils import Vector
from rugakit.io.usdmesh import read_stage
out = {}
# the head as an artist would have it: the neutral mesh, the surprise expression (frame 7) as a shape key
neutral, surprise = read_stage(asset, frame=1).meshes[0], read_stage(asset, frame=7).meshes[0]
me, ob, key, rest = shape_keyed_mesh("head", neutral, surprise, "surprise")
sc = bpy.context.scene
assert bpy.ops.ruga.preset_material(preset="skin") == {"FINISHED"}  # one click: stores Pref, wires, OSL on
nt = ob.active_material.node_tree
out["rest_attr"] = [n.attribute_name for n in nt.nodes if n.bl_idname == "ShaderNodeAttribute"]
# the forehead: above the middle of the face's top band (the face looks down -Y), seen from 8 cm in front
front = (np.abs(rest[:, 0]) < 0.03) & (rest[:, 1] < np.quantile(rest[:, 1], 0.3))
z = rest[front, 2]
band = front & (rest[:, 2] > np.quantile(z, 0.85)) & (rest[:, 2] < np.quantile(z, 0.97))
target = Vector(rest[band].mean(0).tolist())
out["target"] = list(target)
cd = bpy.data.cameras.new("cam"); co = bpy.data.objects.new("cam", cd); sc.collection.objects.link(co); sc.camera = co
co.location = target + Vector((0.0, -0.08, 0.035))
co.rotation_euler = Vector((0.0, 1.0, 0.0)).to_track_quat("-Z", "Z").to_euler()
cd.lens, cd.sensor_width, cd.clip_start, cd.clip_end = 50.0, 36.0, 0.001, 10.0
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN")); sc.collection.objects.link(sun)
sun.data.energy = 3.0
sun.rotation_euler = Vector((0.0, 0.6, -1.0)).to_track_quat("-Z", "Y").to_euler()  # raking light from above
world = bpy.data.worlds.new("w"); world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.3
sc.world = world
W = H = 96
render = small_renderer(sc, work, W, H)
def anisotropy(img):  # |d/dy| over |d/dx| of the luminance in the middle of the frame
    c = img.mean(-1)[H // 4:-H // 4, W // 4:-W // 4]
    return float(np.abs(np.diff(c, axis=0)).mean() / max(np.abs(np.diff(c, axis=1)).mean(), 1e-9))
for weight, name in ((0.0, "neutral"), (1.0, "surprise")):
    key.value = weight
    img = render(name)
    out[name] = {"coverage": float((img.sum(-1) > 0.02).mean()), "anisotropy": anisotropy(img)}
print("RESULT " + json.dumps(out))
'''


def _run_face_script(script_text: str, addon_zip: str, tmp_path, asset: str = ICT_FACE) -> dict:
    """Run one of the face scripts on `asset` in a fresh bpy process (the add-on installed into a private user
    dir) and return its RESULT record; skips when the face is absent."""
    if not os.path.isfile(ICT_FACE):
        pytest.skip(f"{ICT_FACE} is absent (the ICT-FaceKit head is not in this checkout)")
    user = tmp_path / "user"
    user.mkdir()
    script = tmp_path / "face_script.py"
    script.write_text(script_text.replace("# MESH_HELPER", MESH_HELPER))
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(user), RUGA_TOOLS=TOOLS)
    proc = subprocess.run([sys.executable, str(script), addon_zip, str(tmp_path), asset], capture_output=True,
                          text=True, env=env, timeout=600)
    lines = [l for l in proc.stdout.splitlines() if l.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(lines[-1][7:])


def test_ict_face_one_click(addon_zip, tmp_path):
    """The one-click skin material on a real scanned head (ICT-FaceKit, MIT): the raised brows fold the forehead
    into horizontal lines that the neutral face does not have. Uses data/ict_face/ (provenance and licence
    in its README)."""
    r = _run_face_script(FACE_SCRIPT, addon_zip, tmp_path)
    assert r["rest_attr"] == ["Pref"]
    assert r["neutral"]["coverage"] > 0.9 and r["surprise"]["coverage"] > 0.9, r
    # horizontal forehead lines: the image varies faster vertically than horizontally, much more than at rest
    assert r["surprise"]["anisotropy"] > 1.3 * r["neutral"]["anisotropy"], r
    print(f"ICT face: anisotropy neutral {r['neutral']['anisotropy']:.2f}, surprise {r['surprise']['anisotropy']:.2f}")


IMPORT_SCRIPT = FACE_PREAMBLE + r'''
with silenced():
    assert bpy.ops.wm.usd_import(filepath=asset) == {"FINISHED"}  # File > Import > USD, as an artist would
sc = bpy.context.scene
ob = next(o for o in sc.objects if o.type == "MESH")
out = {"attributes": sorted(a.name for a in ob.data.attributes if not a.name.startswith(".")),
       "modifiers": [m.type for m in ob.modifiers], "frames": [sc.frame_start, sc.frame_end]}
for o in sc.objects:
    o.select_set(o is ob)
bpy.context.view_layer.objects.active = ob
assert bpy.ops.ruga.preset_material(preset="skin") == {"FINISHED"}
nt = ob.active_material.node_tree
out["rest_attr"] = [n.attribute_name for n in nt.nodes if n.bl_idname == "ShaderNodeAttribute"]
sc.camera = next(o for o in sc.objects if o.type == "CAMERA")
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN")); sc.collection.objects.link(sun)
sun.data.energy = 3.0
from mathutils import Vector
sun.rotation_euler = Vector((0.3, 0.6, -1.0)).to_track_quat("-Z", "Y").to_euler()
render = small_renderer(sc, work, 128, 128)
sc.frame_set(7)  # surprise
img = render("face_frame7")
np.save(os.path.join(work, "face_frame7.npy"), img.astype(np.float32))
out["coverage"] = float((img.sum(-1) > 0.02).mean())
print("RESULT " + json.dumps(out))
'''
FACE_REF = os.path.join(REPO, "tests", "tools", "data", "ict_face_addon_frame7.npy")


def test_ict_face_usd_import_render_matches_reference(addon_zip, tmp_path):
    """The face as an artist gets it: Blender's own USD importer (the expressions as a Mesh Sequence Cache, Pref
    and st as attributes), the add-on's one-click skin material, frame 7 (surprise) rendered through the asset's
    camera, compared with a committed reference (RUGA_UPDATE_REFS=1 rewrites it): mean absolute difference under
    0.005 and under 1% of pixels off by more than 0.05 (8 samples, seed 0, 2 threads: noise alone is below)."""
    r = _run_face_script(IMPORT_SCRIPT, addon_zip, tmp_path)
    assert "Pref" in r["attributes"] and "st" in r["attributes"] and r["modifiers"] == ["MESH_SEQUENCE_CACHE"], r
    assert r["rest_attr"] == ["Pref"] and r["frames"] == [1, 40], r
    assert r["coverage"] > 0.2, r
    img = np.load(tmp_path / "face_frame7.npy")
    if os.environ.get("RUGA_UPDATE_REFS") == "1" or not os.path.exists(FACE_REF):
        if os.environ.get("RUGA_UPDATE_REFS") != "1":
            pytest.fail(f"no reference {FACE_REF}; RUGA_UPDATE_REFS=1 creates it")
        np.save(FACE_REF, img)
    ref = np.load(FACE_REF)
    assert ref.shape == img.shape
    d = np.abs(img - ref).max(-1)
    assert d.mean() < 0.005 and (d > 0.05).mean() < 0.01, f"mean {d.mean():.4f}, share > 0.05: {(d > 0.05).mean():.3%}"


#: The asset through File > Import > USD, its mesh selected and active, its attribute names in `out`.
IMPORT_ACTIVE = r'''
with silenced():
    assert bpy.ops.wm.usd_import(filepath=asset) == {"FINISHED"}
sc = bpy.context.scene
ob = next(o for o in sc.objects if o.type == "MESH")
for o in sc.objects:
    o.select_set(o is ob)
bpy.context.view_layer.objects.active = ob
out = {"attributes": sorted(a.name for a in ob.data.attributes if not a.name.startswith("."))}
'''

REGIONS_SCRIPT = FACE_PREAMBLE + IMPORT_ACTIVE + r'''
for name in ("region", "region2"):
    a = ob.data.attributes.get(name)
    if a is not None:
        v = np.zeros(len(a.data)); a.data.foreach_get("value", v)
        out[name] = {"domain": a.domain, "values": v.tolist()}
assert bpy.ops.ruga.preset_material(preset="skin_forehead") == {"FINISHED"}
nt = ob.active_material.node_tree
node = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeScript" and "region" in n.inputs)
out["links"] = {name: [l.from_node.attribute_name, l.from_socket.identifier] for name in ("region", "region2")
                for l in node.inputs[name].links}
print("RESULT " + json.dumps(out))
'''
ICT_REGIONS = os.path.join(REPO, "data", "ict_face", "ict_face_regions.usda")

MAPS_SCRIPT = FACE_PREAMBLE + IMPORT_ACTIVE + r'''
assert bpy.ops.ruga.preset_material(preset="skin", maps=True) == {"FINISHED"}
nt = ob.active_material.node_tree
scripts = sorted((n for n in nt.nodes if n.bl_idname == "ShaderNodeScript"), key=lambda n: n.location[0])
out["scripts"] = [n.name for n in scripts]
w = nt.nodes["ruga_wrinkles"]
out["base"] = [[l.from_node.name, l.from_socket.name] for name in ("base_height", "base_gradient")
               for l in w.inputs[name].links]
out["maps_inputs"] = [k for k in ("map1", "map1_angle", "map4", "weight_mode") if k in nt.nodes["ruga_wrinklemaps"].inputs]
print("RESULT " + json.dumps(out))
'''

STRAIN_SCRIPT = FACE_PREAMBLE + IMPORT_ACTIVE + r'''
for f in (1, 25):  # the primvars' time samples through the importer's Mesh Sequence Cache
    sc.frame_set(f)
    me = ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    a = me.attributes.get("strain_diag")
    v = np.zeros(len(a.data) * 3); a.data.foreach_get("vector", v)
    out[f"diag{f}"] = {"domain": a.domain, "values": v.tolist()}
assert bpy.ops.ruga.preset_material(preset="skin_elbow") == {"FINISHED"}
nt = ob.active_material.node_tree
node = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeScript" and "strain_diag" in n.inputs)
out["links"] = {name: [l.from_node.attribute_name, l.from_socket.identifier] for name in
                ("strain_diag", "strain_offdiag", "strain_curvature") for l in node.inputs[name].links}
print("RESULT " + json.dumps(out))
'''


def test_wrinkle_maps_one_click(addon_zip, tmp_path):
    """Preset Material with Authored Wrinkle Maps: ruga_wrinklemaps under the preset's layers, its height and
    gradient into the wrinkles' base height and gradient, its map inputs on the node for the artist to fill."""
    r = _run_face_script(MAPS_SCRIPT, addon_zip, tmp_path, ICT_REGIONS)
    assert r["scripts"] == ["ruga_wrinklemaps", "ruga_wrinkles", "ruga_microstructure"], r["scripts"]
    assert r["base"] == [["ruga_wrinklemaps", "Height"], ["ruga_wrinklemaps", "Height Gradient"]], r["base"]
    assert r["maps_inputs"] == ["map1", "map1_angle", "map4", "weight_mode"], r["maps_inputs"]


def test_strain_layer_one_click(addon_zip, tmp_path):
    """The per-vertex strain of tools/ruga strain through Blender's USD importer: the time-sampled primvars arrive as
    point attributes that play back per frame (0 at rest, the frame's strain at the bend; read here with pxr), and
    the one-click material links each into the ruga_wrinkles input of its name through an Attribute node's Vector."""
    from rugakit.io.usdmesh import read_stage

    layer = tmp_path / "elbow_strain.usda"
    proc = subprocess.run([os.path.join(REPO, "tools", "ruga"), "strain", os.path.join(REPO, "scenes", "elbow.usda"),
                           "-o", str(layer)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = _run_face_script(STRAIN_SCRIPT, addon_zip, tmp_path, str(layer))
    assert {"strain_diag", "strain_offdiag", "strain_curvature"} <= set(r["attributes"]), r["attributes"]
    for f in (1, 25):
        ref = read_stage(str(layer), f).meshes[0].strain["strain_diag"]
        got = np.array(r[f"diag{f}"]["values"]).reshape(-1, 3)
        assert r[f"diag{f}"]["domain"] == "POINT" and got.shape == ref.shape, (f, got.shape, ref.shape)
        assert np.abs(got - ref).max() < 1e-6, f"frame {f}: {np.abs(got - ref).max():.3g}"
    assert np.abs(ref).max() > 0.1, "the bend's strain is missing at frame 25"
    assert r["links"] == {n: [n, "Vector"] for n in ("strain_diag", "strain_offdiag", "strain_curvature")}, r["links"]


def test_ict_face_regions_one_click(addon_zip, tmp_path):
    """The painted skin regions (ict_face_regions.usda, tools/ruga facemask) through Blender's USD importer:
    the primvars region and region2 arrive as point attributes with the layer's values (read here with pxr), and
    the one-click material links each into the ruga_wrinkles input of its name through an Attribute node's Fac."""
    from rugakit.io.usdmesh import read_stage

    r = _run_face_script(REGIONS_SCRIPT, addon_zip, tmp_path, ICT_REGIONS)
    assert {"region", "region2"} <= set(r["attributes"]), r["attributes"]
    masks = read_stage(ICT_REGIONS, 1).meshes[0].masks
    for name in ("region", "region2"):
        assert r[name]["domain"] == "POINT", r[name]["domain"]
        got = np.array(r[name]["values"])
        assert got.shape == masks[name].shape and np.abs(got - masks[name]).max() < 1e-6, name
        assert r["links"][name] == [name, "Fac"], r["links"]
