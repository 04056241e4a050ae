# liftmpc-fit: the offline Ceres tool (parameter estimation, Gauss-Newton cost
# verification). Ceres is used here only; the online solver uses ceres/jet.h.
if(NOT LIFTMPC_BUILD_FIT)
  return()
endif()
find_package(Ceres QUIET)
find_package(nlohmann_json 3 QUIET)
if(NOT TARGET Ceres::ceres OR NOT nlohmann_json_FOUND OR NOT TARGET liftmpc_models)
  message(STATUS "liftmpc-fit: skipped (needs Ceres, nlohmann_json and liftmpc_models)")
  return()
endif()

# Eigen ABI. Debian's static libceres is compiled for generic x86-64 (SSE2,
# Eigen's 16-byte alignment). The project's -march=native (AVX-512 on the build
# machine) changes Eigen's alignment and its out-of-line template instantiations
# (aligned_malloc/free, GEMM kernels...), which Ceres and the liftmpc code both
# define; linked into one binary the linker keeps one copy of each, so memory
# allocated by one variant is freed by the other (observed: free() of an invalid
# pointer in OcpSolver::stage_terms, and inside Ceres' DENSE_SVD covariance).
# So every translation unit of liftmpc-fit and of its tests, including private
# copies of the models / solver / JSON sources compiled here, is compiled for
# generic x86-64 like Ceres (the PUBLIC option below overrides -march=native; the
# last -march wins). The fit binaries never link the liftmpc_* libraries.
set(_fit_have_verify OFF)
if(TARGET liftmpc_solver AND TARGET liftmpc_json AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/verify.cpp)
  set(_fit_have_verify ON)
else()
  message(STATUS "liftmpc-fit: 'verify' disabled (needs liftmpc_solver and liftmpc_json)")
endif()
file(GLOB _fit_dep_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/models/src/*.cpp)
if(_fit_have_verify)
  file(GLOB _fit_solver_sources CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/solver/src/integrators/*.cpp ${PROJECT_SOURCE_DIR}/solver/src/qp/*.cpp
    ${PROJECT_SOURCE_DIR}/solver/src/ocp/*.cpp ${PROJECT_SOURCE_DIR}/solver/src/rti/*.cpp
    ${PROJECT_SOURCE_DIR}/common/src/*.cpp)
  list(APPEND _fit_dep_sources ${_fit_solver_sources})
endif()
add_library(liftmpc_fit_deps STATIC ${_fit_dep_sources})
target_include_directories(liftmpc_fit_deps PUBLIC ${PROJECT_SOURCE_DIR}/models/include
  ${PROJECT_SOURCE_DIR}/solver/include ${PROJECT_SOURCE_DIR}/common/include)
target_link_libraries(liftmpc_fit_deps PUBLIC liftmpc_jet Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(liftmpc_fit_deps PUBLIC -march=x86-64 -mtune=generic)
endif()

set(_fit_sources src/collocation.cpp src/data.cpp src/identify.cpp)
if(_fit_have_verify)
  list(APPEND _fit_sources src/verify.cpp)
endif()
add_library(liftmpc_fit_core STATIC ${_fit_sources})
target_include_directories(liftmpc_fit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(liftmpc_fit_core PUBLIC liftmpc_fit_deps Ceres::ceres)
if(_fit_have_verify)
  target_compile_definitions(liftmpc_fit_core PUBLIC LIFTMPC_FIT_HAVE_VERIFY=1)
endif()
set(LIFTMPC_FIT_HAVE_VERIFY ${_fit_have_verify} PARENT_SCOPE)

add_executable(liftmpc-fit src/main.cpp)
target_link_libraries(liftmpc-fit PRIVATE liftmpc_fit_core)
install(TARGETS liftmpc-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
