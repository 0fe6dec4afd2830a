# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Writing the shaders out for other hosts: MaterialX nodedefs (genosl), UsdShade materials and definitions,
the Blender add-on zip, and the RenderMan pattern lint. Reads interfaces and the contract, never the renderer."""
