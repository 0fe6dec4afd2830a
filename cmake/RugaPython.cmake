# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# Creates Ruga's Python environments at configure time: ${RUGA_VENV} (default build/venv) with the pinned
# requirements/render.txt (the runtime: bpy needs CPython 3.11 exactly) and, with RUGA_EVAL_TOOLS, the tests' and
# evaluation tools' requirements/eval.txt in the same environment; and build/venv-oiio with OpenImageIO's tools
# (its wheel needs numpy>=2, bpy numpy<2: the one pair of pins that cannot share an environment).

set(RUGA_VENV "${CMAKE_BINARY_DIR}/venv" CACHE PATH "Ruga's Python environment (created at configure time)")
if(DEFINED BUILD_TESTING AND NOT BUILD_TESTING)
    set(_ruga_eval_default OFF)
else()
    set(_ruga_eval_default ON)
endif()
option(RUGA_EVAL_TOOLS "Add the tests' and evaluation tools' requirements (requirements/eval.txt) to build/venv"
       ${_ruga_eval_default})
if(RUGA_EVAL_TOOLS)
    set(RUGA_REQUIREMENTS "${CMAKE_SOURCE_DIR}/requirements/eval.txt")
else()
    set(RUGA_REQUIREMENTS "${CMAKE_SOURCE_DIR}/requirements/render.txt")
endif()

find_program(RUGA_PYTHON311 NAMES python3.11 DOC "CPython 3.11 (bpy 5.0.1 is built for it)")
if(NOT RUGA_PYTHON311)
    find_package(Python3 3.11 EXACT COMPONENTS Interpreter)
    if(NOT Python3_FOUND)
        message(FATAL_ERROR "Ruga needs CPython 3.11 (PyPI bpy 5.0.1 is built for it); install python3.11 "
                            "or set RUGA_PYTHON311")
    endif()
    set(RUGA_PYTHON311 "${Python3_EXECUTABLE}" CACHE FILEPATH "" FORCE)
endif()

# ruga_python_env(DIR REQUIREMENTS) creates/updates one environment; a stamp holding the requirements' hash
# makes re-configuring cheap and re-installs only when the pins change.
function(ruga_python_env dir requirements)
    # the hash covers the file and what it includes (-r), and the pinned pip
    file(STRINGS "${requirements}" _includes REGEX "^-r ")
    set(_text "")
    foreach(_f IN ITEMS "${CMAKE_SOURCE_DIR}/requirements/pip.txt" "${requirements}" ${_includes})
        string(REGEX REPLACE "^-r +" "" _f "${_f}")
        if(NOT IS_ABSOLUTE "${_f}")
            get_filename_component(_dir "${requirements}" DIRECTORY)
            set(_f "${_dir}/${_f}")
        endif()
        file(READ "${_f}" _part)
        string(APPEND _text "${_part}")
    endforeach()
    string(SHA256 _hash "${_text}")
    set(_stamp "${dir}/.ruga-requirements.sha256")
    set(_have "")
    if(EXISTS "${_stamp}")
        file(READ "${_stamp}" _have)
    endif()
    if(NOT EXISTS "${dir}/bin/python" OR NOT _have STREQUAL _hash)
        message(STATUS "Ruga: creating the Python environment ${dir} from ${requirements}")
        execute_process(COMMAND "${RUGA_PYTHON311}" -m venv "${dir}" RESULT_VARIABLE _rc)
        if(NOT _rc EQUAL 0)
            message(FATAL_ERROR "Ruga: '${RUGA_PYTHON311} -m venv ${dir}' failed (${_rc})")
        endif()
        execute_process(  # pip 25.1 and later show a progress bar while installing too
            COMMAND "${dir}/bin/python" -m pip install --disable-pip-version-check -q
                    -r "${CMAKE_SOURCE_DIR}/requirements/pip.txt"
            RESULT_VARIABLE _rc)
        if(NOT _rc EQUAL 0)
            message(FATAL_ERROR "Ruga: installing requirements/pip.txt into ${dir} failed (${_rc})")
        endif()
        execute_process(
            COMMAND "${dir}/bin/python" -m pip install --disable-pip-version-check -r "${requirements}"
            RESULT_VARIABLE _rc)
        if(NOT _rc EQUAL 0)
            message(FATAL_ERROR "Ruga: installing ${requirements} into ${dir} failed (${_rc})")
        endif()
        file(WRITE "${_stamp}" "${_hash}")
    endif()
    message(STATUS "Ruga: Python environment ${dir}")
endfunction()

set(RUGA_VENV_PYTHON "${RUGA_VENV}/bin/python")
ruga_python_env("${RUGA_VENV}" "${RUGA_REQUIREMENTS}")
# OpenImageIO's tools (maketx --bumpslopes, oiiotool, idiff) in their own environment (numpy 2)
set(RUGA_OIIO_VENV "${CMAKE_BINARY_DIR}/venv-oiio" CACHE PATH "OpenImageIO command-line tools environment")
ruga_python_env("${RUGA_OIIO_VENV}" "${CMAKE_SOURCE_DIR}/requirements/oiio.txt")
