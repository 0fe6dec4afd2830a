# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Blender's own Gabor Texture node baked on a Ruga scene's rest pose, as NumPy arrays: a reference from outside
the project for Ruga's phasor fold field (include/ruga/noise/phasor.h).

Why: Ruga's phasor folds are a crease profile applied to the phase of a sparse Gabor convolution, after Tricard et
al., "Procedural Phasor Noise", ACM TOG 38(4), 2019 (SIGGRAPH 2019). Blender 4.3+ ships the same construction in
its Gabor Texture node (``ShaderNodeTexGabor``; Cycles ``kernel/svm/gabor.h``, which cites Lagae et al. 2009,
Tavernier et al. 2019 and Tricard et al. 2019): it sums complex Gabor kernels and outputs the imaginary part
(Value), the argument (Phase, Tricard's Eq. 9) and the modulus (Intensity, Eq. 8) of the sum. So "Blender's Gabor
Texture phase through the same profile" is an independent implementation of the phasor idea to compare the
shader's field with: its spectrum, its envelope statistics, its crest shape.

What :func:`bake_gabor` does: it loads a USD scene with the harness (:class:`rugakit.render.harness.Session`, the same
USD import, rest-pose attribute and UV bake as ``ruga bake``), drives a Gabor Texture node (type 3D) with the rest
pose (an Attribute node reading the rest attribute, as the harness binds ``Pref``), routes each output through an
Emission shader and bakes it over UV space (``bpy.ops.object.bake(type='EMIT', margin=0)`` into a float Non-Color
image, one bake per output), and applies the profile in NumPy.

Blender's conventions, read from the Cycles kernel the ``bpy`` 5.0.1 wheel ships
(``bpy/5.0/scripts/addons_core/cycles/source/kernel/svm/gabor.h``, ``svm_node_tex_gabor``) and checked by the
spectral peak of the bakes (tests/tools/test_blender_gabor.py):

- the node evaluates the noise at ``Vector * Scale``, on a grid of unit cells, each holding 8 kernels of unit radius
  (a Gaussian ``exp(-pi d^2)`` times a Hann window, cut at d = 1); the kernel's carrier is
  ``exp(2 pi i Frequency <d, orientation>)``. So Frequency counts cycles per unit of scaled space (per kernel
  radius), and the pattern's wavelength in the units of Vector is ``1 / (Scale * Frequency)``;
- 3D type: the orientation is the *frequency vector's* direction (normalised by the node): crests run across it;
- Anisotropy 1 is fully anisotropic (every kernel along the orientation), 0 isotropic;
- outputs are remapped: Value = Im / (6 sigma) / 2 + 1/2 (mean 1/2, about [0, 1]), Phase = (atan2(Im, Re) + pi) /
  (2 pi) in [0, 1], Intensity = |Re + i Im| / (6 sigma), sigma = sqrt(8 * 0.5 / (4 sqrt 2)) for 3D.

Coordinates: the scenes' rest pose is in object space, in metres, so ``frequency`` (cycles per metre of rest length)
= Scale * Frequency; ``kernel_frequency`` is the node's Frequency (cycles per kernel radius, Blender's default 2),
and Scale = frequency / kernel_frequency. On a plane the bake's pixel pitch in rest metres is the plane's rest
width / res (0.2 m / res on compress_sweep).

Runs inside the calling process (``import bpy``; Blender has one global state, so one Session per process at a
time, as everywhere in the harness).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..contract.interface import ShaderInterface
from ..io.usdmesh import read_stage
from ..reference.folds import phasor_profile
from ..render.harness import Session
from ..site.paths import resolve_scene

#: The Gabor Texture outputs, by the names of the arrays bake_gabor returns.
OUTPUTS = {"value": "Value", "phase": "Phase", "intensity": "Intensity"}
#: Blender's default Frequency socket value: carrier cycles per kernel radius (per unit of Vector * Scale).
BLENDER_DEFAULT_FREQUENCY = 2.0


class GaborSession(Session):
    """A harness Session whose material is a Gabor Texture node on the rest pose instead of a Script node: the
    Session's own scene loading (``load_stage``) and UV bake (``bake``) then work unchanged."""

    def set_gabor(self, scale: float, kernel_frequency: float, direction: Sequence[float], anisotropy: float,
                  offset: Sequence[float] = (0.0, 0.0, 0.0)) -> Any:
        """(Re)build the material: Attribute (the rest attribute) + ``offset`` (object units) -> Gabor Texture (3D)
        -> Emission; returns the Gabor node. Its outputs are the bake outputs ``Value``, ``Phase``, ``Intensity``."""
        mat, nt = self._fresh_material("ruga_blender_gabor")
        attr = nt.nodes.new("ShaderNodeAttribute")
        attr.attribute_type = "GEOMETRY"
        attr.attribute_name = self.rest_attribute
        add = nt.nodes.new("ShaderNodeVectorMath")
        add.operation = "ADD"
        add.inputs[1].default_value = tuple(float(x) for x in offset)
        nt.links.new(attr.outputs["Vector"], add.inputs[0])
        gabor = nt.nodes.new("ShaderNodeTexGabor")
        gabor.gabor_type = "3D"
        gabor.inputs["Scale"].default_value = float(scale)
        gabor.inputs["Frequency"].default_value = float(kernel_frequency)
        gabor.inputs["Anisotropy"].default_value = float(anisotropy)
        gabor.inputs["Orientation"].default_value = tuple(float(x) for x in direction)
        nt.links.new(add.outputs["Vector"], gabor.inputs["Vector"])
        self._finish_material(mat, nt, gabor, ShaderInterface("blender_gabor", "", {},
                                                              {name: {"type": "float"} for name in OUTPUTS.values()}))
        return gabor


def _offset_vector(seed_offset: float | Sequence[float], scale: float) -> tuple[float, float, float]:
    """seed_offset in Blender noise cells (units of 1/Scale): a number s shifts along z by s cells, a triple as
    given; returned in object units."""
    if np.ndim(seed_offset) == 0:
        cells = (0.0, 0.0, float(seed_offset))  # type: ignore[arg-type]
    else:
        cells = tuple(float(x) for x in seed_offset)  # type: ignore[union-attr]
        if len(cells) != 3:
            raise ValueError(f"seed_offset {seed_offset!r}: expected a number or 3 numbers")
    return (cells[0] / scale, cells[1] / scale, cells[2] / scale)


def bake_gabor(scene: str = "compress_sweep", frame: float = 8, res: int = 512, frequency: float = 250.0,
               direction: Sequence[float] = (1.0, 0.0, 0.0), bandwidth_anisotropy: float = 1.0,
               seed_offset: float | Sequence[float] = 0.0, ratio: float = 0.23,
               kernel_frequency: float = BLENDER_DEFAULT_FREQUENCY, svm: bool = False, threads: int = 0,
               session: GaborSession | None = None) -> dict[str, np.ndarray]:
    """Bake Blender's Gabor Texture (3D) on the rest pose of `scene` at `frame` over UV space, `res` x `res`.

    scene: a scene name of scenes/ or a USD path (rugakit.site.paths.resolve_scene); frame: its time code (the deformed
    pose the bake rasterises; the pattern itself lives on the rest pose, so it is the same at every frame).
    frequency: cycles per metre (scene unit) of rest length along `direction` (rest-pose object space): the node's
    frequency vector, so crests run across it and the dominant wavelength is 1 / frequency. bandwidth_anisotropy:
    the node's Anisotropy (1 fully anisotropic). seed_offset: a shift of the noise's coordinates in Blender noise
    cells (a number: along z, which on the z = 0 planes gives another realisation of the same statistics; a triple:
    as given); the node has no seed. ratio: the crease profile's harmonic ratio. kernel_frequency: the node's
    Frequency socket (cycles per kernel radius; Scale = frequency / kernel_frequency), which sets the relative
    bandwidth: the Gaussian envelope exp(-pi d^2) transforms to exp(-pi k^2), whose power has a standard deviation
    of 1 / (2 sqrt(pi)) = 0.28 cycles per unit of scaled space (a little more with the Hann window), so the band's
    relative width is about 0.28 / kernel_frequency. svm: evaluate with SVM instead of the harness's OSL (both
    bake; at 512 px on compress_sweep, Value and Intensity agreed within 6e-6 and the phase within 1.1e-3 rad, the
    largest differences where the intensity nears 0). session: reuse a GaborSession (a fresh one otherwise,
    `threads` render threads, 0: all cores or RUGA_THREADS).

    Returns float64 (res, res) arrays, row 0 at the top (st.t = 1 - (r + 0.5) / res, as ``ruga bake``):

    - ``value``: the node's Value output as Blender gives it (Im / (6 sigma) / 2 + 1/2, mean 1/2);
    - ``phase``: the Phase output in radians, 2 pi Phase - pi = atan2(Im, Re), in [-pi, pi];
    - ``intensity``: the Intensity output (|phasor| / (6 sigma));
    - ``profile``: rugakit.reference.folds.phasor_profile(phase, ratio), computed in NumPy from the baked phase (not with
      math nodes): -sum_{n=1..4} ratio^(n-1) cos(n phase) / sqrt(0.5 sum ratio^(2n-2)), unit rms;
    - ``coverage``: 1 inside a UV chart, 0 outside (the other arrays are 0 there; profile too).
    """
    if res < 1:
        raise ValueError(f"res {res}: expected a positive resolution")
    if not frequency > 0 or not kernel_frequency > 0:
        raise ValueError(f"frequency {frequency}, kernel_frequency {kernel_frequency}: expected positive values")
    d = np.asarray(direction, dtype=np.float64)
    if d.shape != (3,) or not np.linalg.norm(d) > 0:
        raise ValueError(f"direction {direction!r}: expected a non-zero 3-vector")
    scale = frequency / kernel_frequency
    s = session or GaborSession(threads=threads)
    s.load_stage(read_stage(resolve_scene(scene), frame))
    s.scene.cycles.shading_system = not svm
    s.set_gabor(scale, kernel_frequency, tuple(d / np.linalg.norm(d)), bandwidth_anisotropy,
                _offset_vector(seed_offset, scale))
    out: dict[str, np.ndarray] = {}
    cov = s.bake("coverage", res, res)[..., 0].astype(np.float64) > 0
    for key, socket in OUTPUTS.items():
        out[key] = s.bake(socket, res, res)[..., 0].astype(np.float64)
    out["phase"] = np.where(cov, 2.0 * np.pi * out["phase"] - np.pi, 0.0)
    out["profile"] = np.where(cov, phasor_profile(out["phase"], ratio), 0.0)
    out["coverage"] = cov.astype(np.float64)
    return out
