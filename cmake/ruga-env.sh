# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
#
# ruga-env.sh: put an installed Ruga (or a build tree) on the paths renderers and USD read. Source it from
# bash or zsh:   . /opt/ruga/ruga-env.sh
# It locates itself, so the folder can move. Each variable is appended to, never replaced:
#   RMAN_SHADERPATH, ARNOLD_PLUGIN_PATH      the compiled shaders (shaders/*.oso), found by name (info:id)
#   MATERIALX_SEARCH_PATH, PXR_MTLX_PLUGIN_SEARCH_PATHS
#                                            the MaterialX library (materialx/ruga/)
#   PXR_SDR_FS_PLUGIN_SEARCH_PATHS, PXR_SDR_FS_PLUGIN_ALLOWED_EXTS (and the PXR_NDR_ names of USD < 25.05)
#                                            USD's filesystem discovery of the shader definitions
#                                            (usd/shaders/<id>.usda), so the materials (usd/materials/) resolve
#                                            their shaders in stock USD tools: usdchecker, usdview, Hydra

_ruga_self=${BASH_SOURCE[0]:-$0}
RUGA_ROOT=$(cd "$(dirname "$_ruga_self")" && pwd)
export RUGA_ROOT
unset _ruga_self

_ruga_append() {  # _ruga_append VAR VALUE SEP: VAR gains VALUE unless it has it already
    eval "_ruga_cur=\${$1:-}"
    case "$3$_ruga_cur$3" in
        *"$3$2$3"*) ;;
        "$3$3") eval "export $1=\"\$2\"" ;;
        *) eval "export $1=\"\$_ruga_cur\$3\$2\"" ;;
    esac
    unset _ruga_cur
}

_ruga_append RMAN_SHADERPATH "$RUGA_ROOT/shaders" :
_ruga_append ARNOLD_PLUGIN_PATH "$RUGA_ROOT/shaders" :
_ruga_append MATERIALX_SEARCH_PATH "$RUGA_ROOT/materialx" :
_ruga_append PXR_MTLX_PLUGIN_SEARCH_PATHS "$RUGA_ROOT/materialx" :
for _ruga_kind in SDR NDR; do
    _ruga_append "PXR_${_ruga_kind}_FS_PLUGIN_SEARCH_PATHS" "$RUGA_ROOT/usd/shaders" :
    _ruga_append "PXR_${_ruga_kind}_FS_PLUGIN_ALLOWED_EXTS" usda :
done
unset _ruga_kind
unset -f _ruga_append
