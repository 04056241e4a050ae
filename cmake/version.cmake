# liftmpc::version: the generated header liftmpc/version.hpp with the project's one
# version number (project(VERSION) in the top-level CMakeLists.txt). Every binary's
# --version prints it; installed with the types component.
configure_file(${CMAKE_CURRENT_LIST_DIR}/version.hpp.in
  ${PROJECT_BINARY_DIR}/generated/version/liftmpc/version.hpp @ONLY)
add_library(liftmpc_version INTERFACE)
add_library(liftmpc::version ALIAS liftmpc_version)
target_include_directories(liftmpc_version INTERFACE
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/version>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
