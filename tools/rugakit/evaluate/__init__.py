# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Measuring the shaders against the world: texture statistics and metrics, the control group, ruga iqa,
analyze and fit, regression images (ruga regress), Blender's own Gabor Texture as a reference from outside."""
