# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Pictures and numbers for people: the demo's figures, the bench, sweeps, microstructure sheets and contact
sheets."""
