# Install rules of the SDK (docs/sdk.md). Included by the top-level CMakeLists.txt
# after every part, so that it sees all targets.
#
# Components of the installed package (find_package(liftmpc COMPONENTS ...)), each
# with its own export set liftmpc-<comp>-targets.cmake and its own install
# component liftmpc_<comp> (cmake --install --component liftmpc_<comp>):
#   types   liftmpc::types (the plain structs), liftmpc::version (liftmpc/version.hpp)
#   json    liftmpc::json (JSON forms of the structs)
#   models  liftmpc::models (model interface, registry, models), liftmpc::jet
#   solver  liftmpc::solver (OcpSolver), liftmpc::integrators, liftmpc::qp, liftmpc::ocp
#   dds     liftmpc::dds (wire types, conversion, participant helper)
#   client  liftmpc::client (consumer API of liftmpc-service, no DDS types in its headers)
#   references  liftmpc::references (targets by cost-row name, fitted parameters; needs models)
# Install component `runtime` (the default for install() rules without COMPONENT):
# the binaries, share/liftmpc (examples, profiles, the SDK consumer examples), the
# systemd unit and the docs.
include(CMakePackageConfigHelpers)
set(LIFTMPC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/liftmpc)
set(LIFTMPC_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/liftmpc)

# comp -> targets (export name = target name without the liftmpc_ prefix)
set(_sdk_types liftmpc_types liftmpc_version)
set(_sdk_json liftmpc_json)
set(_sdk_models liftmpc_jet liftmpc_models)
set(_sdk_solver liftmpc_integrators liftmpc_qp liftmpc_ocp liftmpc_solver)
set(_sdk_dds liftmpc_dds)
set(_sdk_client liftmpc_client)
set(_sdk_references liftmpc_references)
# comp -> header folders (installed under include/, *.hpp and *.h)
set(_hdr_models ${PROJECT_SOURCE_DIR}/models/include)
set(_hdr_solver ${PROJECT_SOURCE_DIR}/solver/include)
set(_hdr_dds ${PROJECT_SOURCE_DIR}/idl/include)
set(_hdr_client ${PROJECT_SOURCE_DIR}/client/include)

set(LIFTMPC_SDK_COMPONENTS "")
set(_installed_gen_dirs "")
foreach(comp types json models solver dds client references)
  set(_ok TRUE)
  foreach(t ${_sdk_${comp}})
    if(NOT TARGET ${t})
      set(_ok FALSE)
    endif()
  endforeach()
  if(NOT _ok)
    message(STATUS "liftmpc SDK: component '${comp}' not built; not installed")
    continue()
  endif()
  list(APPEND LIFTMPC_SDK_COMPONENTS ${comp})
  foreach(t ${_sdk_${comp}})
    string(REPLACE "liftmpc_" "" _export_name ${t})
    set_target_properties(${t} PROPERTIES EXPORT_NAME ${_export_name})
    # Include folders given as plain paths are build-tree paths: wrap them; the
    # installed target finds its headers under include/.
    set(_add_install_dir FALSE)
    foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
      get_target_property(_dirs ${t} ${_prop})
      if(NOT _dirs)
        continue()
      endif()
      set(_wrapped "")
      foreach(_d IN LISTS _dirs)
        if(_d MATCHES "^\\$<")
          list(APPEND _wrapped "${_d}")
        else()
          list(APPEND _wrapped "$<BUILD_INTERFACE:${_d}>")
          string(FIND "${_d}" "${PROJECT_SOURCE_DIR}/" _in_src)
          string(FIND "${_d}" "${PROJECT_BINARY_DIR}/" _in_bin)
          if(_in_src EQUAL 0 OR _in_bin EQUAL 0)
            set(_add_install_dir TRUE)
          endif()
          # Generated headers (the DDS types) are installed from the build tree.
          if(_in_bin EQUAL 0 AND NOT _d IN_LIST _installed_gen_dirs)
            list(APPEND _installed_gen_dirs ${_d})
            install(DIRECTORY ${_d}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT liftmpc_${comp}
              FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
          endif()
        endif()
      endforeach()
      if(_prop STREQUAL "INTERFACE_INCLUDE_DIRECTORIES" AND _add_install_dir)
        list(APPEND _wrapped "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
      endif()
      set_property(TARGET ${t} PROPERTY ${_prop} "${_wrapped}")
    endforeach()
  endforeach()
  # Eigen in public headers: consumers must compile with the same instruction set
  # as the libraries (Eigen's alignment and out-of-line kernels depend on it; see
  # fit/CMakeLists.txt). Portable builds (the .deb) carry no flag.
  if(NOT LIFTMPC_PORTABLE AND comp MATCHES "^(models|solver)$")
    foreach(t ${_sdk_${comp}})
      get_target_property(_type ${t} TYPE)
      if(NOT _type STREQUAL "INTERFACE_LIBRARY")
        target_compile_options(${t} INTERFACE $<INSTALL_INTERFACE:-march=native>)
      endif()
    endforeach()
  endif()
  install(TARGETS ${_sdk_${comp}} EXPORT liftmpc_${comp}Targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT liftmpc_${comp}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT liftmpc_${comp})
  install(EXPORT liftmpc_${comp}Targets NAMESPACE liftmpc:: FILE liftmpc-${comp}-targets.cmake
    DESTINATION ${LIFTMPC_CMAKE_DIR} COMPONENT liftmpc_${comp})
  if(DEFINED _hdr_${comp})
    install(DIRECTORY ${_hdr_${comp}}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT liftmpc_${comp}
      FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
  endif()
endforeach()
if(types IN_LIST LIFTMPC_SDK_COMPONENTS)
  install(FILES ${PROJECT_SOURCE_DIR}/common/include/liftmpc/types.hpp
    ${PROJECT_SOURCE_DIR}/common/include/liftmpc/limits.hpp
    ${PROJECT_SOURCE_DIR}/common/include/liftmpc/schemes.hpp
    ${PROJECT_BINARY_DIR}/generated/version/liftmpc/version.hpp
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liftmpc COMPONENT liftmpc_types)
endif()
if(json IN_LIST LIFTMPC_SDK_COMPONENTS)
  install(FILES ${PROJECT_SOURCE_DIR}/common/include/liftmpc/json.hpp
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liftmpc COMPONENT liftmpc_json)
endif()

# The package configuration: with the config files of every component (the
# config loads only those asked for, and what they need).
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/liftmpcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/liftmpcConfig.cmake INSTALL_DESTINATION ${LIFTMPC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/liftmpcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/liftmpcConfig.cmake ${PROJECT_BINARY_DIR}/liftmpcConfigVersion.cmake
  DESTINATION ${LIFTMPC_CMAKE_DIR} COMPONENT liftmpc_types)

# --- runtime ----------------------------------------------------------------------
if(TARGET liftmpc-bench)
  install(TARGETS liftmpc-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${LIFTMPC_SHARE_DIR}/examples COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/profiles/ DESTINATION ${LIFTMPC_SHARE_DIR}/profiles COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/client/example/ DESTINATION ${LIFTMPC_SHARE_DIR}/sdk/client COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/CHANGELOG.md ${PROJECT_SOURCE_DIR}/LICENSE
  DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
