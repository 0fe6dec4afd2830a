# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The rules the shaders and every host share: a shader's interface and what its metadata allows, the network
rules (which layer feeds which) and their Blender wiring (both shipped in the add-on as they are), the presets,
and what every subcommand shares."""
