# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# ctest drives everything: one test per pytest module under tests/tools/, one per declarative test directory
# under tests/shaders/ (proofs, run by tests/runner.py) and tests/regress/ (regression images, run by
# `tools/ruga regress`, which writes build/tests/regress/<name>/junit.xml and, on failure, report.html).

# Resources: each test declares PROCESSORS 1 and its renders use every core (RUGA_THREADS unset). A test is
# mostly serial Python (bpy start-up, scene building, NumPy checks) between short render bursts, so with
# `ctest -j2` one test's render takes both cores while the other runs Python (one-thread renders,
# RUGA_THREADS=1, leave a core idle in every serial phase: slower). A test's bakes run in one kept process
# (rugakit.worker), which spares Python's and Blender's start-up per bake. COST (seconds measured in a full
# fresh-clone run: the suite 1193 s) orders the long tests first on a fresh build, as CI's is (ctest learns
# real costs after one run).
set(RUGA_TEST_ENV "RUGA_BUILD_DIR=${CMAKE_BINARY_DIR}" "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools"
                  "PYTHONDONTWRITEBYTECODE=1")
set(RUGA_TEST_COSTS "tools/fuzz=430" "tools/fitted_presets=220" "tools/fit=160" "tools/bench=125" "tools/cluster=95"
                    "shaders/wrinklemaps_face=90" "shaders/binding=70" "shaders/wrinkles=60"
                    "tools/integration_blender=60" "tools/robustness=55" "tools/quickstart=55" "shaders/face=50"
                    "shaders/deform_planes=45" "tools/integration_mtlx=40" "tools/regress=40" "shaders/folds=40"
                    "tools/glsl_bake=125" "tools/glsl_wrinklemaps=40")

# The tools tests prove the front ends over the OSL embedded in bpy, so empty RUGA_OSLC/RUGA_OSLINFO keep
# `ruga oslc`/`ruga info` on it even where upstream OSL is built; tools/upstream_osl tests the upstream paths.
file(GLOB _tool_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_*.py")
foreach(_t IN LISTS _tool_tests)
    get_filename_component(_n "${_t}" NAME_WE)
    string(REGEX REPLACE "^test_" "" _n "${_n}")
    if(_n STREQUAL "upstream_osl" AND NOT RUGA_UPSTREAM_OSL_PREFIXES)
        continue()  # needs upstream OSL; registered only where it is built or installed (so it never just skips)
    endif()
    add_test(NAME tools/${_n}
             COMMAND "${RUGA_VENV_PYTHON}" -m pytest -q -p no:cacheprovider "${_t}"
             WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
    if(_n STREQUAL "upstream_osl")
        set_tests_properties(tools/${_n} PROPERTIES ENVIRONMENT "${RUGA_TEST_ENV}" LABELS "tools;testshade")
    else()
        set_tests_properties(tools/${_n} PROPERTIES ENVIRONMENT "${RUGA_TEST_ENV};RUGA_OSLC=;RUGA_OSLINFO="
                             LABELS tools)
    endif()
endforeach()

file(GLOB _shader_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shaders/*/test.toml"
                                           "${CMAKE_CURRENT_SOURCE_DIR}/regress/*/test.toml")
foreach(_t IN LISTS _shader_tests)
    get_filename_component(_dir "${_t}" DIRECTORY)
    get_filename_component(_n "${_dir}" NAME)
    get_filename_component(_suite "${_dir}" DIRECTORY)
    get_filename_component(_suite "${_suite}" NAME)
    # backends = ["cycles", "testshade"] in test.toml (default: cycles only)
    file(STRINGS "${_t}" _backends REGEX "^backends *=")
    if(_suite STREQUAL "regress")  # regression images run through the studio-facing `ruga regress`
        add_test(NAME ${_suite}/${_n}
                 COMMAND "${CMAKE_SOURCE_DIR}/tools/ruga" regress "${_dir}"
                         --out "${CMAKE_BINARY_DIR}/tests/regress/${_n}"
                 WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
        set_tests_properties(${_suite}/${_n} PROPERTIES ENVIRONMENT "${RUGA_TEST_ENV}" LABELS ${_suite})
    elseif(NOT _backends OR _backends MATCHES "\"cycles\"")
        add_test(NAME ${_suite}/${_n}
                 COMMAND "${RUGA_VENV_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/runner.py" "${_dir}"
                 WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
        set_tests_properties(${_suite}/${_n} PROPERTIES ENVIRONMENT "${RUGA_TEST_ENV}" LABELS ${_suite})
    endif()
    if(RUGA_TESTSHADE AND _backends MATCHES "\"testshade\"")
        add_test(NAME testshade/${_n}
                 COMMAND "${RUGA_VENV_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/runner.py" --backend testshade
                         "${_dir}"
                 WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
        set_tests_properties(testshade/${_n} PROPERTIES ENVIRONMENT "${RUGA_TEST_ENV}" LABELS testshade)
    endif()
endforeach()

get_property(_all_tests DIRECTORY PROPERTY TESTS)
foreach(_t IN LISTS _all_tests)
    set_tests_properties(${_t} PROPERTIES PROCESSORS 1)
endforeach()
foreach(_c IN LISTS RUGA_TEST_COSTS)
    string(REPLACE "=" ";" _c "${_c}")
    list(GET _c 0 _name)
    list(GET _c 1 _cost)
    if(TEST ${_name})
        set_tests_properties(${_name} PROPERTIES COST ${_cost})
    endif()
endforeach()

# upstream oslc -Werror of both shaders with every upstream OSL built (the shaders-osl-<version> targets do it
# at build time; this test redoes it from the sources so ctest reports it per version)
if(RUGA_UPSTREAM_OSL_PREFIXES)
    string(REPLACE ";" "|" _sources "${RUGA_SHADER_SOURCES}")
    foreach(_prefix _ver IN ZIP_LISTS RUGA_UPSTREAM_OSL_PREFIXES RUGA_UPSTREAM_OSL_VERSIONS)
        add_test(NAME osl-${_ver}/oslc_werror
                 COMMAND "${CMAKE_COMMAND}" "-DOSLC=${_prefix}/bin/oslc" "-DINCLUDE=${CMAKE_SOURCE_DIR}/include"
                         "-DOUT=${CMAKE_BINARY_DIR}/tests/osl-${_ver}" "-DSOURCES=${_sources}"
                         -P "${CMAKE_CURRENT_SOURCE_DIR}/oslc_werror.cmake")
        set_tests_properties(osl-${_ver}/oslc_werror PROPERTIES LABELS testshade)
    endforeach()
endif()
