# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The network rules: how the layers of a Ruga network feed one another, and which Principled BSDF inputs a preset
may set. The harness's beauty material, the bench, the MaterialX, UsdShade and add-on emitters and the Blender
add-on (which ships this module beside wiring.py) all take their links from ``layer_connections``.

Standard library only: the add-on imports it inside Blender, without rugakit.
"""

from __future__ import annotations

from typing import Any, Iterable

#: How a later shader of a beauty network takes an earlier one's outputs (input name -> output name).
#: The strain rules hand ruga_wrinkles' deformation analysis to ruga_microstructure's furrows, which then do not
#: repeat it.
LAYER_LINKS = {"base_height": "height", "base_gradient": "height_gradient", "wrinkle_amount": "wrinkle_amount",
               "compression_dir": "compression_dir", "slope_covariance": "slope_covariance",
               "base_slope_covariance": "slope_covariance", "stretch": "stretch", "compression": "compression",
               "stretch_dir": "stretch_dir"}

#: Principled BSDF inputs a preset's "material" block may set (JSON key -> socket name).
MATERIAL_SOCKETS = {
    "base_color": "Base Color", "roughness": "Roughness", "metallic": "Metallic", "ior": "IOR",
    "subsurface_weight": "Subsurface Weight", "subsurface_radius": "Subsurface Radius",
    "subsurface_scale": "Subsurface Scale", "specular_ior_level": "Specular IOR Level",
    "coat_weight": "Coat Weight", "sheen_weight": "Sheen Weight",
}


def layer_connections(inputs: Iterable[str], outputs: Iterable[str],
                      layer_links: dict[str, str] | None = None) -> list[tuple[str, str]]:
    """The (input, output) pairs that link a later layer with ``inputs`` to an earlier one with ``outputs``:
    every rule of ``layer_links`` (default LAYER_LINKS) whose input the later layer has and whose output the
    earlier one has, in the rules' order."""
    inputs, outputs = set(inputs), set(outputs)
    return [(inp, out) for inp, out in (LAYER_LINKS if layer_links is None else layer_links).items()
            if inp in inputs and out in outputs]


def network_order(infos: list[dict[str, Any]], layer_links: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Shader interfaces (``rugakit.contract.info.query`` records) in layering order: the more of the rules'
    inputs a shader takes, the later it comes (ruga_wrinkles takes base_height and base_gradient;
    ruga_microstructure also wrinkle_amount, compression_dir, slope_covariance and the strain); ties keep name
    order."""
    links = LAYER_LINKS if layer_links is None else layer_links

    def takes(info: dict[str, Any]) -> int:
        return sum(1 for p in info["parameters"] if not p["output"] and p["name"] in links)
    return sorted(infos, key=lambda i: (takes(i), i["name"]))
