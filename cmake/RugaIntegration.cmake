# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# Renderer and pipeline integration built from the compiled shaders (part of ALL):
#   addon      build/ruga_blender.zip: the Blender add-on (extension) with the .oso files, presets.json and the
#              wiring contract (tools/ruga addon)
#   materialx  build/materialx/ruga/: MaterialX nodedefs with genosl implementations, and genglsl for
#              ruga_wrinkles (tools/ruga mtlx)
#   usd        build/usd/shaders/: UsdShade shader definitions (tools/ruga usdshade --definitions-only)
# All read the shaders' compiled interfaces, so a new shader or parameter is picked up on the next build.
# Included from the top-level CMakeLists.txt after the shaders target (uses RUGA_SHADER_OBJECTS).

set(_ruga_py_env "${CMAKE_COMMAND}" -E env "RUGA_BUILD_DIR=${CMAKE_BINARY_DIR}" "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools"
    "PYTHONDONTWRITEBYTECODE=1" "${RUGA_VENV_PYTHON}")

# ----------------------------------------------------------------------------------------------- addon
set(RUGA_ADDON_ZIP "${CMAKE_BINARY_DIR}/ruga_blender.zip")
file(GLOB RUGA_ADDON_SOURCES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/addon/ruga_blender/*.py"
     "${CMAKE_SOURCE_DIR}/addon/ruga_blender/*.toml")
add_custom_command(
    OUTPUT "${RUGA_ADDON_ZIP}"
    COMMAND ${_ruga_py_env} -m rugakit.emit.addon -o "${RUGA_ADDON_ZIP}" ${RUGA_SHADER_OBJECTS}
    DEPENDS ${RUGA_SHADER_OBJECTS} ${RUGA_ADDON_SOURCES} "${CMAKE_SOURCE_DIR}/shaders/presets.json"
            "${CMAKE_SOURCE_DIR}/tools/rugakit/emit/addon.py" "${CMAKE_SOURCE_DIR}/tools/rugakit/contract/network.py"
            "${CMAKE_SOURCE_DIR}/tools/rugakit/contract/wiring.py"
    COMMENT "Packing the Blender add-on ${RUGA_ADDON_ZIP}"
    VERBATIM)
add_custom_target(addon ALL DEPENDS "${RUGA_ADDON_ZIP}")
add_dependencies(addon shaders)

# ------------------------------------------------------------------------------------------- materialx
set(RUGA_MTLX_DIR "${CMAKE_BINARY_DIR}/materialx")
set(RUGA_MTLX_OUTPUTS "${RUGA_MTLX_DIR}/ruga/ruga_defs.mtlx" "${RUGA_MTLX_DIR}/ruga/genosl/ruga_genosl_impl.mtlx")
# the shaders with a genglsl implementation too (tools/rugakit/emit/glsl.py GLSL_SHADERS): its function file
# expands the headers with the C preprocessor (without one, ruga mtlx writes genosl alone and says so), so it
# depends on all of them
find_program(RUGA_CPP cpp)
set(RUGA_GLSL_SHADERS "")
if(RUGA_CPP)
    set(RUGA_GLSL_SHADERS ruga_wrinkles ruga_microstructure)
endif()
file(GLOB_RECURSE _ruga_headers CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/include/ruga/*.h")
foreach(_oso IN LISTS RUGA_SHADER_OBJECTS)
    get_filename_component(_n "${_oso}" NAME_WE)
    list(APPEND RUGA_MTLX_OUTPUTS "${RUGA_MTLX_DIR}/ruga/genosl/mx_${_n}.osl")
    if(_n IN_LIST RUGA_GLSL_SHADERS)
        list(APPEND RUGA_MTLX_OUTPUTS "${RUGA_MTLX_DIR}/ruga/genglsl/mx_${_n}.glsl")
        set(_ruga_glsl_impl "${RUGA_MTLX_DIR}/ruga/genglsl/ruga_genglsl_impl.mtlx")
    endif()
endforeach()
if(DEFINED _ruga_glsl_impl)
    list(APPEND RUGA_MTLX_OUTPUTS ${_ruga_glsl_impl})
endif()
add_custom_command(
    OUTPUT ${RUGA_MTLX_OUTPUTS}
    COMMAND ${_ruga_py_env} -m rugakit.emit.mtlx --out "${RUGA_MTLX_DIR}" ${RUGA_SHADER_OBJECTS}
    DEPENDS ${RUGA_SHADER_OBJECTS} ${RUGA_SHADER_SOURCES} "${CMAKE_SOURCE_DIR}/tools/rugakit/emit/mtlx.py"
            "${CMAKE_SOURCE_DIR}/tools/rugakit/emit/glsl.py" ${_ruga_headers}
    COMMENT "Writing the MaterialX library ${RUGA_MTLX_DIR}/ruga"
    VERBATIM)
add_custom_target(materialx ALL DEPENDS ${RUGA_MTLX_OUTPUTS})
add_dependencies(materialx shaders)


# ----------------------------------------------------------------------------------------------------- usd
# build/usd/shaders/<id>.usda: one UsdShade shader definition per shader, its source asset relative to the .oso
# (../../shaders/<id>.oso, the same in the build tree and the install tree), read by USD's filesystem discovery
# (ruga-env.sh). The preset materials are committed in scenes/materials/ (tools/ruga usdshade regenerates them).
set(RUGA_USD_DEFS_DIR "${CMAKE_BINARY_DIR}/usd/shaders")
set(RUGA_USD_DEFS)
foreach(_oso IN LISTS RUGA_SHADER_OBJECTS)
    get_filename_component(_n "${_oso}" NAME_WE)
    list(APPEND RUGA_USD_DEFS "${RUGA_USD_DEFS_DIR}/${_n}.usda")
endforeach()
add_custom_command(
    OUTPUT ${RUGA_USD_DEFS}
    COMMAND ${_ruga_py_env} -m rugakit.emit.usdshade --definitions-only --definitions "${RUGA_USD_DEFS_DIR}"
            ${RUGA_SHADER_OBJECTS}
    DEPENDS ${RUGA_SHADER_OBJECTS} "${CMAKE_SOURCE_DIR}/tools/rugakit/emit/usdshade.py"
    COMMENT "Writing the USD shader definitions ${RUGA_USD_DEFS_DIR}"
    VERBATIM)
add_custom_target(usd ALL DEPENDS ${RUGA_USD_DEFS})
add_dependencies(usd shaders)
configure_file("${CMAKE_SOURCE_DIR}/cmake/ruga-env.sh" "${CMAKE_BINARY_DIR}/ruga-env.sh" COPYONLY)

# ------------------------------------------------------------------------------------------------- install
# cmake --install build --prefix /opt/ruga: a self-contained package folder, as renderer plug-ins ship
# (docs/install.md): shaders/, include/ruga/, materialx/ruga/, usd/{shaders,materials}/, blender/, ruga-env.sh
install(FILES "${RUGA_ADDON_ZIP}" DESTINATION blender)
install(DIRECTORY "${RUGA_MTLX_DIR}/ruga" DESTINATION materialx)
install(FILES ${RUGA_USD_DEFS} DESTINATION usd/shaders)
file(GLOB RUGA_USD_MATERIALS CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/scenes/materials/*.usda")
install(FILES ${RUGA_USD_MATERIALS} DESTINATION usd/materials)
install(FILES "${CMAKE_SOURCE_DIR}/scenes/elbow.usda" DESTINATION usd)  # the scene elbow_skin.usda binds
install(FILES "${CMAKE_SOURCE_DIR}/cmake/ruga-env.sh" DESTINATION .)
install(FILES "${CMAKE_SOURCE_DIR}/LICENSE" DESTINATION .)
