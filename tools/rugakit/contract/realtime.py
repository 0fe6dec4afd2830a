# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The real-time inputs: what a MaterialX nodedef takes beyond its shader's parameters for the GLSL path, where
there are no file names. GLSL samples a map's textures (filename inputs, bound by the host as samplers:
ruga_wrinklemaps' maps and masks, ruga_microstructure's baked height) and takes as plain inputs what OSL asks the
texture system about the map's file: its channel count, the direction it records, whether a mask is bound
(rugakit.emit.glsl generates them, rugakit.render.glslbake fills them from the files). OSL, which looks maps up by
name, takes them and ignores them.

Standard library only.
"""

from __future__ import annotations

#: one map's real-time inputs, {n} its number: (name, MaterialX type, default, doc)
_MAP_HOST_INPUTS = (
    ("map{n}_image", "filename", "", "Map {n}'s texture: a height map's one channel, a normal map's RGB, or a "
     "bump-slopes map's first three channels (h, h_u, h_v)."),
    ("map{n}_image2", "filename", "", "A bump-slopes map's last three channels (h_u^2, h_v^2, h_u h_v)."),
    ("map{n}_mask_image", "filename", "", "Map {n}'s mask texture (its channel map{n}_mask_channel is read)."),
    ("map{n}_channels", "integer", 0, "Map {n}'s channel count: 1 (height), 3 (normal), 6 (bump slopes, across "
     "map{n}_image and map{n}_image2); 0: no texture bound."),
    ("map{n}_angle_recorded", "integer", 0, "1 where map {n}'s file records its direction (ruga:compression_angle)."),
    ("map{n}_recorded_angle", "float", 0.0, "The direction map {n}'s file records, in degrees (read with "
     "map{n}_direction = map)."),
    ("map{n}_mask_bound", "integer", 0, "1 where a mask texture is bound to map{n}_mask_image."),
)
#: ruga_microstructure's baked height's (height_map) real-time inputs: (name, MaterialX type, default, doc)
_HEIGHT_MAP_HOST_INPUTS = (
    ("height_map_image", "filename", "", "Baked Height's texture: a bump-slopes map's first three channels (h, h_u, "
     "h_v)."),
    ("height_map_image2", "filename", "", "Baked Height's last three channels (h_u^2, h_v^2, h_u h_v)."),
    ("height_map_channels", "integer", 0, "Baked Height's channel count: 6 (bump slopes, tools/ruga b2r, across "
     "height_map_image and height_map_image2); 0: no texture bound (no baked height; so is any count below 6)."),
)
#: the real-time inputs of a shader's nodedef (above): name -> (MaterialX type, default, doc)
HOST_INPUTS = {
    "ruga_wrinklemaps": {name.format(n=n): (kind, default, doc.format(n=n))
                         for n in range(1, 5) for name, kind, default, doc in _MAP_HOST_INPUTS},
    "ruga_microstructure": {name: (kind, default, doc) for name, kind, default, doc in _HEIGHT_MAP_HOST_INPUTS},
}
#: each real-time input's page (MaterialX uifolder): a "Real time" folder under its file parameter's page
HOST_FOLDERS = {
    "ruga_wrinklemaps": {name.format(n=n): f"Map {n}/Real time" for n in range(1, 5) for name, *_ in _MAP_HOST_INPUTS},
    "ruga_microstructure": {name: "Layering/Baked/Real time" for name, *_ in _HEIGHT_MAP_HOST_INPUTS},
}
