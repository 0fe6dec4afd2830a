# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Making what the shaders read: the reference scenes, per-vertex strain primvars, painted face regions,
authored wrinkle maps and baked slope moments."""
