# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# The OSL compiler and ruga_oslc_compile(), modelled on OSL's own src/shaders/CMakeLists.txt.
#
# Compiler: RUGA_OSLC (cache) if set, else a real `oslc` in OSL_ROOT/bin or on PATH, else `tools/ruga oslc`, the oslc-compatible
# front end to the compiler embedded in bpy. Both write Make-style dependency files (-MMD -MF), consumed
# through add_custom_command(DEPFILE), so a shader rebuilds exactly when one of the headers it includes changes.

# OSL_ROOT (CMake or environment variable): an installed OSL, searched before PATH.
find_program(RUGA_OSLC NAMES oslc HINTS "${OSL_ROOT}/bin" "$ENV{OSL_ROOT}/bin"
             DOC "OSL compiler (a real oslc; empty: use tools/ruga oslc)")
if(RUGA_OSLC)
    set(RUGA_OSLC_COMMAND "${RUGA_OSLC}")
    # (upstream oslc has no --version: its --help's first line names it)
    execute_process(COMMAND "${RUGA_OSLC}" --help OUTPUT_VARIABLE _v ERROR_VARIABLE _v)
    string(REGEX MATCH "compiler [0-9.]+" _v "${_v}")
    message(STATUS "Ruga: OSL compiler ${RUGA_OSLC} (${_v})")
else()
    set(RUGA_OSLC_COMMAND "${CMAKE_COMMAND}" -E env "RUGA_BUILD_DIR=${CMAKE_BINARY_DIR}"
        "${CMAKE_SOURCE_DIR}/tools/ruga" oslc --embedded)
    # the front end is part of the compiler: a change to it rebuilds the shaders
    set(RUGA_OSLC_FRONTEND "${CMAKE_SOURCE_DIR}/tools/ruga" "${CMAKE_SOURCE_DIR}/tools/rugakit/render/oslc.py"
        "${CMAKE_SOURCE_DIR}/tools/rugakit/site/toolchain.py")
    message(STATUS "Ruga: no oslc on PATH; compiling with tools/ruga oslc (OSL embedded in bpy)")
endif()

# ruga_oslc_compile(OSL <file.osl> [OUTPUT <file.oso>] [INCLUDE_DIRS dir...] [DEFINES NAME[=VAL]...]
#                   [DEPENDS file...] [OUTPUT_VAR <var>] [COMPILER command...])
# Compiles one shader with warnings treated as errors (Ruga's shaders compile warning-free). COMPILER replaces
# RUGA_OSLC_COMMAND (the upstream builds of cmake/RugaUpstreamOSL.cmake compile their own copies with it).
function(ruga_oslc_compile)
    cmake_parse_arguments(ARG "" "OSL;OUTPUT;OUTPUT_VAR" "INCLUDE_DIRS;DEFINES;DEPENDS;COMPILER" ${ARGN})
    if(NOT ARG_COMPILER)
        set(ARG_COMPILER ${RUGA_OSLC_COMMAND})
    endif()
    if(NOT ARG_OSL)
        message(FATAL_ERROR "ruga_oslc_compile: OSL <file> is required")
    endif()
    get_filename_component(_name "${ARG_OSL}" NAME_WE)
    get_filename_component(_src "${ARG_OSL}" ABSOLUTE)
    if(NOT ARG_OUTPUT)
        set(ARG_OUTPUT "${CMAKE_BINARY_DIR}/shaders/${_name}.oso")
    endif()
    set(_args)
    foreach(_d IN LISTS ARG_INCLUDE_DIRS)
        list(APPEND _args "-I${_d}")
    endforeach()
    foreach(_d IN LISTS ARG_DEFINES)
        list(APPEND _args "-D${_d}")
    endforeach()
    set(_dep "${ARG_OUTPUT}.d")
    get_filename_component(_outdir "${ARG_OUTPUT}" DIRECTORY)
    add_custom_command(
        OUTPUT "${ARG_OUTPUT}"
        COMMAND "${CMAKE_COMMAND}" -E make_directory "${_outdir}"
        COMMAND ${ARG_COMPILER} -Werror ${_args} -MMD -MF "${_dep}" -MT "${ARG_OUTPUT}" -o "${ARG_OUTPUT}" "${_src}"
        MAIN_DEPENDENCY "${_src}"
        DEPENDS ${ARG_DEPENDS} ${RUGA_OSLC_FRONTEND}
        DEPFILE "${_dep}"
        COMMENT "oslc ${_name}.osl -> ${ARG_OUTPUT}"
        VERBATIM)
    if(ARG_OUTPUT_VAR)
        set(${ARG_OUTPUT_VAR} "${ARG_OUTPUT}" PARENT_SCOPE)
    endif()
endfunction()
