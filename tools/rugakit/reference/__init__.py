# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""NumPy references written from the formulas, independently of the shaders: the strain analysis, the hash and
noises, the fold mechanics and morphology, and the reference scenes' motions with their closed-form strains."""
