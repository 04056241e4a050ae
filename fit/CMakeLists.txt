# liftmpc-fit: the offline Ceres tool (parameter estimation, Gauss-Newton cost
# verification). Ceres is used here only; the online solver uses ceres/jet.h.
#
# One solver build (docs/fit.md, "One solver build"). liftmpc-fit links the same
# liftmpc_models / liftmpc_solver / liftmpc_json libraries as the service, compiled
# with the project's flags (-march=native unless LIFTMPC_PORTABLE). Ceres is
# linked as Debian's *shared* libceres.so, never the static libceres.a:
# - Debian's Ceres is compiled for generic x86-64 (SSE2, Eigen's 16-byte
#   alignment); native code may use 64-byte alignment (AVX-512). Linked statically
#   into one binary, Ceres' and liftmpc's out-of-line Eigen template code (the same
#   symbol names, e.g. aligned_malloc/free, GEMM kernels) would be merged by the
#   linker into one copy, so memory allocated by one variant is freed by the other
#   (observed with libceres.a: free() of an invalid pointer in Ceres' DENSE_SVD
#   covariance).
# - libceres.so is built with hidden visibility: it exports no Eigen symbol, so its
#   Eigen code stays private to it. What crosses the boundary is Ceres' public
#   API: raw double arrays, std::vector, and option/summary structs that contain
#   no Eigen type (checked: their sizeof/alignof are the same under Ceres' flags
#   and ours). Eigen objects never cross it.
# tests/fit/check_one_build.cmake proves both points and fails on a mismatch.
if(NOT LIFTMPC_BUILD_FIT)
  return()
endif()
find_package(Ceres QUIET)
find_package(nlohmann_json 3 QUIET)
find_library(LIFTMPC_CERES_SHARED_LIBRARY NAMES libceres.so
  DOC "Debian's shared Ceres (libceres3); liftmpc-fit never links the static libceres.a")
if(NOT TARGET Ceres::ceres OR NOT LIFTMPC_CERES_SHARED_LIBRARY OR NOT nlohmann_json_FOUND
   OR NOT TARGET liftmpc_models OR NOT TARGET liftmpc_jet)
  message(STATUS "liftmpc-fit: skipped (needs Ceres with its shared library, nlohmann_json and liftmpc_models)")
  return()
endif()
get_target_property(_ceres_inc Ceres::ceres INTERFACE_INCLUDE_DIRECTORIES)
add_library(liftmpc_ceres SHARED IMPORTED)
set_target_properties(liftmpc_ceres PROPERTIES IMPORTED_LOCATION ${LIFTMPC_CERES_SHARED_LIBRARY})
target_include_directories(liftmpc_ceres SYSTEM INTERFACE ${_ceres_inc})
target_link_libraries(liftmpc_ceres INTERFACE glog::glog Eigen3::Eigen ${CMAKE_DL_LIBS})

set(_fit_have_verify OFF)
if(TARGET liftmpc_solver AND TARGET liftmpc_json AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/verify.cpp)
  set(_fit_have_verify ON)
else()
  message(STATUS "liftmpc-fit: 'verify' disabled (needs liftmpc_solver and liftmpc_json)")
endif()

set(_fit_sources src/collocation.cpp src/data.cpp src/identify.cpp src/model_fit.cpp src/build_info.cpp)
if(_fit_have_verify)
  list(APPEND _fit_sources src/verify.cpp)
endif()
add_library(liftmpc_fit_core STATIC ${_fit_sources})
target_include_directories(liftmpc_fit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(liftmpc_fit_core PUBLIC liftmpc_models liftmpc_jet liftmpc_ceres
  nlohmann_json::nlohmann_json Threads::Threads)
if(_fit_have_verify)
  target_link_libraries(liftmpc_fit_core PUBLIC liftmpc_solver liftmpc_json)
  target_compile_definitions(liftmpc_fit_core PUBLIC LIFTMPC_FIT_HAVE_VERIFY=1)
endif()
set(LIFTMPC_FIT_HAVE_VERIFY ${_fit_have_verify} PARENT_SCOPE)

find_package(CLI11 CONFIG REQUIRED)
add_executable(liftmpc-fit src/main.cpp)
target_link_libraries(liftmpc-fit PRIVATE liftmpc_fit_core liftmpc_json CLI11::CLI11)
install(TARGETS liftmpc-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The layout of the Ceres types liftmpc-fit passes to libceres, compiled the way
# Debian compiled Ceres (generic x86-64): compared with liftmpc-fit's own view
# (liftmpc-fit build-info) by tests/fit/check_one_build.cmake. A separate program
# so that no code built with these flags shares a binary with the native build.
add_executable(liftmpc_fit_ceres_abi_probe src/ceres_abi_probe.cpp)
target_link_libraries(liftmpc_fit_ceres_abi_probe PRIVATE liftmpc_ceres)
target_include_directories(liftmpc_fit_ceres_abi_probe PRIVATE ${PROJECT_SOURCE_DIR}/models/include)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(liftmpc_fit_ceres_abi_probe PRIVATE -march=x86-64 -mtune=generic)
endif()
