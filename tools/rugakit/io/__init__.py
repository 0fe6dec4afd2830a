# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Files in and out: EXR, USD meshes, UDIM tiles, colour-space tags, contact sheets and GIFs, atomic writes."""
