# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Running the shaders: the Cycles harness (a session, its renders through a camera, the Script node), ruga bake
and render, the testshade backend, the GLSL bake backend (MaterialX's GLSL renderer: glslbake, glsluv), oslc, and the processes that bake (a kept worker, a task lock, Dask)."""
