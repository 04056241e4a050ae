# liftmpc::client (consumer library of liftmpc-service), the liftmpc-client CLI,
# and the install rules + package config (find_package(liftmpc) -> liftmpc::client).
if(NOT LIFTMPC_BUILD_DDS)
  return()
endif()
if(NOT TARGET liftmpc_dds)
  message(STATUS "liftmpc client: liftmpc_dds not available, skipping liftmpc_client and liftmpc-client")
  return()
endif()

# --- library ---------------------------------------------------------------------
add_library(liftmpc_client STATIC src/client.cpp)
add_library(liftmpc::client ALIAS liftmpc_client)
target_include_directories(liftmpc_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public headers use only the plain structs; DDS stays private (link-only for consumers).
target_link_libraries(liftmpc_client PUBLIC liftmpc_types Threads::Threads PRIVATE liftmpc_dds)
set_target_properties(liftmpc_client PROPERTIES EXPORT_NAME client)

# --- CLI -------------------------------------------------------------------------
find_package(CLI11 CONFIG QUIET)
if(CLI11_FOUND AND TARGET liftmpc_json)
  set(_cli_src cli/main.cpp)
  set(_cli_libs liftmpc_client liftmpc_json CLI11::CLI11)
  # closed-loop needs the benchmark problems, the models and the integrators (plant).
  set(_have_closed_loop ON)
  foreach(t liftmpc_ocp liftmpc_integrators liftmpc_models)
    if(NOT TARGET ${t})
      set(_have_closed_loop OFF)
    endif()
  endforeach()
  if(_have_closed_loop AND EXISTS ${PROJECT_SOURCE_DIR}/solver/include/liftmpc/problems.hpp)
    list(APPEND _cli_src cli/closed_loop.cpp)
    list(APPEND _cli_libs liftmpc_ocp liftmpc_integrators liftmpc_models)
  else()
    set(_have_closed_loop OFF)
    message(STATUS "liftmpc-client: closed-loop disabled (needs liftmpc_ocp, liftmpc_integrators, liftmpc_models)")
  endif()
  add_executable(liftmpc-client ${_cli_src})
  target_link_libraries(liftmpc-client PRIVATE ${_cli_libs})
  if(_have_closed_loop)
    target_compile_definitions(liftmpc-client PRIVATE LIFTMPC_CLIENT_CLOSED_LOOP=1)
  endif()
  install(TARGETS liftmpc-client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT liftmpc_client)
else()
  message(STATUS "liftmpc-client: CLI disabled (needs CLI11 and liftmpc_json)")
endif()

# --- install + package config ----------------------------------------------------
# Component liftmpc_client: the library, what it links (liftmpc_dds, liftmpc_types),
# the public headers, the CLI and the package config.
include(CMakePackageConfigHelpers)
set(_cfg_dir ${CMAKE_INSTALL_LIBDIR}/cmake/liftmpc)
set_target_properties(liftmpc_types PROPERTIES EXPORT_NAME types)
set_target_properties(liftmpc_dds PROPERTIES EXPORT_NAME dds)
# liftmpc_dds (idl/) names its include folders as plain build-tree paths; an
# exported target may only carry them as BUILD_INTERFACE entries. Consumers of
# the installed package never include the DDS headers (client.hpp hides them),
# so the installed liftmpc::dds needs no include folder at all.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs liftmpc_dds ${_prop})
  if(_dirs)
    set(_wrapped "")
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^\\$<")
        list(APPEND _wrapped "${_d}")
      else()
        list(APPEND _wrapped "$<BUILD_INTERFACE:${_d}>")
      endif()
    endforeach()
    set_property(TARGET liftmpc_dds PROPERTY ${_prop} "${_wrapped}")
  endif()
endforeach()
install(TARGETS liftmpc_client liftmpc_dds liftmpc_types EXPORT liftmpcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT liftmpc_client
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT liftmpc_client
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/liftmpc/client.hpp ${PROJECT_SOURCE_DIR}/common/include/liftmpc/types.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/liftmpc COMPONENT liftmpc_client)
install(EXPORT liftmpcTargets NAMESPACE liftmpc:: DESTINATION ${_cfg_dir} COMPONENT liftmpc_client)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/liftmpcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/liftmpcConfig.cmake INSTALL_DESTINATION ${_cfg_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/liftmpcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/liftmpcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/liftmpcConfigVersion.cmake
  DESTINATION ${_cfg_dir} COMPONENT liftmpc_client)
