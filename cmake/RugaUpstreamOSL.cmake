# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# Upstream OSL (oslc, oslinfo, testshade) built from a release source tarball at configure time, cached outside
# the clone, and used beside the OSL embedded in bpy.
#
#   RUGA_OSL_UPSTREAM=ON         build/find it (OFF: the default bpy-only workflow, nothing here runs)
#   RUGA_OSL_SOURCE              the tarball: a path or a URL (default: the upstream release tag's archive)
#   RUGA_OSL_SOURCE_SHA256       its expected SHA-256 (checked when set; a URL without one prints the hash
#                                it got, so it can be pinned)
#   RUGA_OSL_COMPAT_SOURCES      more tarballs (e.g. OSL 1.12) whose oslc only compiles the shaders -Werror
#   RUGA_OSL_CACHE               where builds are kept (default $XDG_CACHE_HOME/ruga or ~/.cache/ruga):
#                                <cache>/osl-<sha256 of the tarball>/{bin,lib,share/OSL/shaders}
#   RUGA_OSL_LLVM_ROOT           LLVM for OSL's JIT (default: the newest of /usr/lib/llvm-{15,14,13})
#   RUGA_OSL_JOBS                parallel jobs of that build (default 2)
#
# tools/install-osl-deps installs the Debian packages the build needs. A build is staged in
# <cache>/osl-<sha>.tmp and renamed into place when complete (under a lock), so an interrupted or failed build
# never leaves a half-built cache entry, and two configures sharing a cache build it once.
#
# Results: RUGA_UPSTREAM_OSLC, RUGA_UPSTREAM_OSLINFO, RUGA_TESTSHADE, RUGA_UPSTREAM_OSL_VERSION (primary),
# RUGA_UPSTREAM_OSL_PREFIXES (primary first, then each compat build), and ${CMAKE_BINARY_DIR}/ruga-toolchain.json
# which tools/ruga reads to find the real oslc/oslinfo/testshade.

option(RUGA_OSL_UPSTREAM "Build upstream OSL (oslc, oslinfo, testshade) from RUGA_OSL_SOURCE and test with it" OFF)
set(RUGA_OSL_SOURCE
    "https://github.com/AcademySoftwareFoundation/OpenShadingLanguage/archive/refs/tags/v1.13.12.0.tar.gz"
    CACHE STRING "Upstream OSL source tarball (path or URL)")
set(RUGA_OSL_SOURCE_SHA256 "" CACHE STRING "Expected SHA-256 of RUGA_OSL_SOURCE (empty: not checked)")
set(RUGA_OSL_COMPAT_SOURCES "" CACHE STRING "More OSL source tarballs whose oslc compiles the shaders -Werror")
if(DEFINED ENV{XDG_CACHE_HOME} AND NOT "$ENV{XDG_CACHE_HOME}" STREQUAL "")
    set(_ruga_cache_default "$ENV{XDG_CACHE_HOME}/ruga")
else()
    set(_ruga_cache_default "$ENV{HOME}/.cache/ruga")
endif()
set(RUGA_OSL_CACHE "${_ruga_cache_default}" CACHE PATH "Cache of upstream OSL builds (outside the clone)")
set(RUGA_OSL_LLVM_ROOT "" CACHE PATH "LLVM root for building OSL (empty: newest /usr/lib/llvm-N found)")
set(RUGA_OSL_JOBS 2 CACHE STRING "Parallel jobs when building upstream OSL")

# _ruga_osl_fetch(SOURCE SHA256 <out-file-var> <out-sha-var>): a local copy of the tarball and its hash.
function(_ruga_osl_fetch source expected out_file out_sha)
    if(source MATCHES "^(https?|ftp)://")
        get_filename_component(_name "${source}" NAME)
        set(_dl "${RUGA_OSL_CACHE}/downloads/${_name}")
        if(NOT EXISTS "${_dl}")
            message(STATUS "Ruga: downloading ${source}")
            file(MAKE_DIRECTORY "${RUGA_OSL_CACHE}/downloads")
            if(expected)
                file(DOWNLOAD "${source}" "${_dl}.part" STATUS _st EXPECTED_HASH SHA256=${expected})
            else()
                file(DOWNLOAD "${source}" "${_dl}.part" STATUS _st)
            endif()
            list(GET _st 0 _code)
            if(NOT _code EQUAL 0)
                file(REMOVE "${_dl}.part")
                list(GET _st 1 _msg)
                message(FATAL_ERROR "Ruga: could not download ${source}: ${_msg}. Without network access pass a "
                                    "local tarball: -DRUGA_OSL_SOURCE=/path/to/osl-<version>.tar.gz")
            endif()
            file(RENAME "${_dl}.part" "${_dl}")
        endif()
        set(source "${_dl}")
    elseif(NOT EXISTS "${source}")
        message(FATAL_ERROR "Ruga: RUGA_OSL_SOURCE ${source} does not exist (a path to an OSL source tarball or "
                            "a URL)")
    endif()
    file(SHA256 "${source}" _sha)
    if(expected AND NOT _sha STREQUAL expected)
        message(FATAL_ERROR "Ruga: ${source} has SHA-256 ${_sha}, expected ${expected} (RUGA_OSL_SOURCE_SHA256)")
    elseif(NOT expected)
        message(STATUS "Ruga: ${source}: SHA-256 ${_sha} (pin it with -DRUGA_OSL_SOURCE_SHA256=${_sha})")
    endif()
    set(${out_file} "${source}" PARENT_SCOPE)
    set(${out_sha} "${_sha}" PARENT_SCOPE)
endfunction()

function(_ruga_osl_llvm_root out)
    if(RUGA_OSL_LLVM_ROOT)
        set(${out} "${RUGA_OSL_LLVM_ROOT}" PARENT_SCOPE)
        return()
    endif()
    foreach(_v 15 14 13)
        if(EXISTS "/usr/lib/llvm-${_v}/lib/cmake/llvm/LLVMConfig.cmake")
            set(${out} "/usr/lib/llvm-${_v}" PARENT_SCOPE)
            return()
        endif()
    endforeach()
    message(FATAL_ERROR "Ruga: no LLVM development files found for building OSL; run tools/install-osl-deps "
                        "(Debian) or pass -DRUGA_OSL_LLVM_ROOT=<llvm prefix>")
endfunction()

# _ruga_osl_run(<log> <what> COMMAND...): run one build step, its output into <log>; fail with the log's tail.
function(_ruga_osl_run log what)
    execute_process(COMMAND ${ARGN} OUTPUT_FILE "${log}" ERROR_FILE "${log}.err" RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
        file(READ "${log}" _out)
        file(READ "${log}.err" _err)
        string(LENGTH "${_out}${_err}" _n)
        set(_all "${_out}${_err}")
        if(_n GREATER 4000)
            math(EXPR _from "${_n} - 4000")
            string(SUBSTRING "${_all}" ${_from} -1 _all)
        endif()
        message(FATAL_ERROR "Ruga: ${what} failed (${_rc}); the end of its log (${log}, ${log}.err):\n${_all}")
    endif()
endfunction()

# ruga_upstream_osl(SOURCE <tarball|URL> [SHA256 <hash>] PREFIX_VAR <var> VERSION_VAR <var> [OSLC_ONLY])
# Builds oslc, oslinfo and testshade from the tarball into <cache>/osl-<sha256> unless already there; with
# OSLC_ONLY, only oslc (no liboslexec, so about a quarter of the time) into <cache>/osl-<sha256>-oslc.
function(ruga_upstream_osl)
    cmake_parse_arguments(ARG "OSLC_ONLY" "SOURCE;SHA256;PREFIX_VAR;VERSION_VAR" "" ${ARGN})
    _ruga_osl_fetch("${ARG_SOURCE}" "${ARG_SHA256}" _tarball _sha)
    set(_exes oslc oslinfo testshade)
    set(_minutes "4 minutes")
    set(_prefix "${RUGA_OSL_CACHE}/osl-${_sha}")
    if(ARG_OSLC_ONLY)
        set(_exes oslc)
        set(_minutes "1-2 minutes")
        set(_prefix "${_prefix}-oslc")
    endif()
    set(_stamp "${_prefix}/ruga-osl.txt")
    if(NOT EXISTS "${_stamp}")
        file(MAKE_DIRECTORY "${RUGA_OSL_CACHE}")
        file(LOCK "${RUGA_OSL_CACHE}/osl-${_sha}.lock" TIMEOUT 3600 RESULT_VARIABLE _lock)
        if(_lock)
            message(FATAL_ERROR "Ruga: could not lock ${RUGA_OSL_CACHE}/osl-${_sha}.lock: ${_lock}")
        endif()
    endif()
    if(NOT EXISTS "${_stamp}")  # (again: another configure may have built it while we waited for the lock)
        _ruga_osl_llvm_root(_llvm)
        file(GLOB _oiio_cfg "/usr/lib/*/cmake/OpenImageIO/OpenImageIOTargets.cmake")
        if(_oiio_cfg AND NOT EXISTS /usr/include/opencv4)
            file(STRINGS "${_oiio_cfg}" _opencv REGEX "/usr/include/opencv4")
            if(_opencv)  # Debian's OpenImageIO config names it in its include paths; CMake rejects a missing one
                message(FATAL_ERROR "Ruga: ${_oiio_cfg} needs /usr/include/opencv4 to exist; run "
                                    "tools/install-osl-deps (it creates it) or 'mkdir /usr/include/opencv4'")
            endif()
        endif()
        set(_work "${_prefix}.tmp")
        file(REMOVE_RECURSE "${_work}")
        file(MAKE_DIRECTORY "${_work}/src")
        string(TIMESTAMP _t0 "%s")
        message(STATUS "Ruga: building upstream OSL from ${_tarball} (LLVM ${_llvm}, ${RUGA_OSL_JOBS} jobs) "
                       "into ${_prefix}; about ${_minutes} on 2 idle cores, logs in ${_work}")
        file(ARCHIVE_EXTRACT INPUT "${_tarball}" DESTINATION "${_work}/src")
        file(GLOB _top LIST_DIRECTORIES true "${_work}/src/*")
        list(LENGTH _top _ntop)
        if(NOT _ntop EQUAL 1 OR NOT EXISTS "${_top}/src/liboslcomp")
            message(FATAL_ERROR "Ruga: ${_tarball} is not an OpenShadingLanguage source tree (one top directory "
                                "holding src/liboslcomp expected)")
        endif()
        foreach(_need testsuite src/doc)
            if(NOT EXISTS "${_top}/${_need}")
                message(FATAL_ERROR "Ruga: ${_tarball} lacks ${_need}/, which OSL's CMake needs (use the whole "
                                    "tree of a release tag)")
            endif()
        endforeach()
        find_program(_ninja NAMES ninja ninja-build)
        if(_ninja)
            set(_gen -G Ninja)
        else()
            set(_gen -G "Unix Makefiles")
        endif()
        _ruga_osl_run("${_work}/configure.log" "configuring OSL"
            "${CMAKE_COMMAND}" -S "${_top}" -B "${_work}/build" ${_gen}
            -DCMAKE_BUILD_TYPE=Release "-DLLVM_ROOT=${_llvm}" -DOSL_BUILD_TESTS=ON -DBUILD_TESTING=ON
            -DOSL_BUILD_PLUGINS=OFF -DUSE_PYTHON=OFF -DUSE_QT=OFF -DUSE_PARTIO=OFF -DINSTALL_DOCS=OFF
            "-DCMAKE_INSTALL_PREFIX=${_prefix}")
        _ruga_osl_run("${_work}/build.log" "building OSL (${_exes})"
            "${CMAKE_COMMAND}" --build "${_work}/build" -j ${RUGA_OSL_JOBS} --target ${_exes})
        set(_stage "${_work}/stage")
        file(MAKE_DIRECTORY "${_stage}/bin" "${_stage}/lib" "${_stage}/share/OSL/shaders")
        foreach(_exe IN LISTS _exes)
            file(COPY "${_work}/build/bin/${_exe}" DESTINATION "${_stage}/bin")
        endforeach()
        file(GLOB _libs "${_work}/build/lib/lib*.so*")
        file(COPY ${_libs} DESTINATION "${_stage}/lib")
        # OSL's CMake forces build-tree run paths (<work>/build/lib), which vanish with the work tree: point the
        # staged binaries and libraries at their own lib/ (and LLVM's) instead; the new path is shorter, so
        # CMake can rewrite it in place.
        file(GLOB _elves "${_stage}/bin/*" "${_stage}/lib/lib*.so.*")
        foreach(_f IN LISTS _elves)
            if(NOT IS_SYMLINK "${_f}")
                file(RPATH_SET FILE "${_f}" NEW_RPATH "\$ORIGIN/../lib:${_llvm}/lib")
            endif()
        endforeach()
        file(GLOB _hdrs "${_top}/src/shaders/*.h")
        file(COPY ${_hdrs} DESTINATION "${_stage}/share/OSL/shaders")
        # (oslc has no --version; its --help names the version: "oslc -- Open Shading Language compiler 1.13.12.0")
        execute_process(COMMAND "${_stage}/bin/oslc" --help OUTPUT_VARIABLE _help ERROR_VARIABLE _help
                        RESULT_VARIABLE _rc)
        string(REGEX MATCH "compiler ([0-9]+\\.[0-9]+\\.[0-9]+(\\.[0-9]+)?)" _m "${_help}")
        set(_ver "${CMAKE_MATCH_1}")
        if(NOT _ver)
            message(FATAL_ERROR "Ruga: the OSL just built does not run (${_stage}/bin/oslc --help: ${_help})")
        endif()
        string(TIMESTAMP _t1 "%s")
        math(EXPR _secs "${_t1} - ${_t0}")
        file(WRITE "${_stage}/ruga-osl.txt"
             "version=${_ver}\nsource=${ARG_SOURCE}\nsha256=${_sha}\nllvm=${_llvm}\nbuild_seconds=${_secs}\n")
        file(REMOVE_RECURSE "${_prefix}")
        file(RENAME "${_stage}" "${_prefix}")
        file(REMOVE_RECURSE "${_work}")
        message(STATUS "Ruga: built OSL ${_ver} in ${_secs} s")
    endif()
    file(LOCK "${RUGA_OSL_CACHE}/osl-${_sha}.lock" RELEASE RESULT_VARIABLE _ignored)
    file(STRINGS "${_stamp}" _v REGEX "^version=")
    string(REPLACE "version=" "" _v "${_v}")
    set(${ARG_PREFIX_VAR} "${_prefix}" PARENT_SCOPE)
    set(${ARG_VERSION_VAR} "${_v}" PARENT_SCOPE)
endfunction()

set(_ruga_installed_osl "")
if(NOT RUGA_OSL_UPSTREAM AND RUGA_OSLC)
    # an installed OSL (RUGA_OSLC, OSL_ROOT or PATH) with oslinfo and testshade beside its oslc: use it as the
    # upstream OSL too (its own shader copies, the testshade tests, tools/ruga's oslinfo/testshade)
    get_filename_component(_bin "${RUGA_OSLC}" DIRECTORY)
    if(EXISTS "${_bin}/oslinfo" AND EXISTS "${_bin}/testshade")
        execute_process(COMMAND "${RUGA_OSLC}" --help OUTPUT_VARIABLE _help ERROR_VARIABLE _help)
        string(REGEX MATCH "compiler ([0-9]+\\.[0-9]+\\.[0-9]+(\\.[0-9]+)?)" _m "${_help}")
        if(CMAKE_MATCH_1)
            get_filename_component(_ruga_installed_osl "${_bin}" DIRECTORY)
            set(RUGA_UPSTREAM_OSL_VERSION "${CMAKE_MATCH_1}")
        endif()
    endif()
endif()

if(_ruga_installed_osl)
    set(_prefix "${_ruga_installed_osl}")
    set(RUGA_UPSTREAM_OSLC "${RUGA_OSLC}")
    get_filename_component(_bin "${RUGA_OSLC}" DIRECTORY)
    set(RUGA_UPSTREAM_OSLINFO "${_bin}/oslinfo")
    set(RUGA_TESTSHADE "${_bin}/testshade")
    set(RUGA_UPSTREAM_OSL_PREFIXES "${_prefix}")
    set(RUGA_UPSTREAM_OSL_VERSIONS "${RUGA_UPSTREAM_OSL_VERSION}")
    message(STATUS "Ruga: installed OSL ${RUGA_UPSTREAM_OSL_VERSION} (${_bin}): testshade tests enabled")
elseif(RUGA_OSL_UPSTREAM)
    ruga_upstream_osl(SOURCE "${RUGA_OSL_SOURCE}" SHA256 "${RUGA_OSL_SOURCE_SHA256}"
                      PREFIX_VAR _prefix VERSION_VAR RUGA_UPSTREAM_OSL_VERSION)
    set(RUGA_UPSTREAM_OSLC "${_prefix}/bin/oslc")
    set(RUGA_UPSTREAM_OSLINFO "${_prefix}/bin/oslinfo")
    set(RUGA_TESTSHADE "${_prefix}/bin/testshade")
    set(RUGA_UPSTREAM_OSL_PREFIXES "${_prefix}")
    set(RUGA_UPSTREAM_OSL_VERSIONS "${RUGA_UPSTREAM_OSL_VERSION}")
    message(STATUS "Ruga: upstream OSL ${RUGA_UPSTREAM_OSL_VERSION}: ${_prefix}")
    foreach(_src IN LISTS RUGA_OSL_COMPAT_SOURCES)
        # a compat entry may carry its hash as <tarball>=<sha256>
        set(_sha "")
        if(_src MATCHES "^(.*)=([0-9a-fA-F]+)$")
            set(_src "${CMAKE_MATCH_1}")
            set(_sha "${CMAKE_MATCH_2}")
        endif()
        ruga_upstream_osl(SOURCE "${_src}" SHA256 "${_sha}" PREFIX_VAR _p VERSION_VAR _v OSLC_ONLY)
        list(APPEND RUGA_UPSTREAM_OSL_PREFIXES "${_p}")
        list(APPEND RUGA_UPSTREAM_OSL_VERSIONS "${_v}")
        message(STATUS "Ruga: upstream OSL ${_v} (compile check only): ${_p}")
    endforeach()
endif()
if(RUGA_UPSTREAM_OSL_PREFIXES)
    string(CONCAT _json "{\n  \"oslc\": \"${RUGA_UPSTREAM_OSLC}\",\n  \"oslinfo\": \"${RUGA_UPSTREAM_OSLINFO}\",\n"
           "  \"testshade\": \"${RUGA_TESTSHADE}\",\n  \"version\": \"${RUGA_UPSTREAM_OSL_VERSION}\",\n"
           "  \"shaders\": \"${CMAKE_BINARY_DIR}/shaders-osl-${RUGA_UPSTREAM_OSL_VERSION}\"\n}\n")
    file(WRITE "${CMAKE_BINARY_DIR}/ruga-toolchain.json.tmp" "${_json}")
    file(RENAME "${CMAKE_BINARY_DIR}/ruga-toolchain.json.tmp" "${CMAKE_BINARY_DIR}/ruga-toolchain.json")
else()
    file(REMOVE "${CMAKE_BINARY_DIR}/ruga-toolchain.json")
endif()
