# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""What this checkout and machine provide: where things are (paths), the one error type, bpy's embedded
libraries (OSL, OpenImageIO, USD, OpenColorIO), the upstream OSL tools, an X display and
MaterialX's GLSL renderer off-screen (display, glsl), output capture and progress.
Imports nothing else of rugakit."""
