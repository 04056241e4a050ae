cmake_minimum_required(VERSION 3.25)
project(liftmpc VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Options (every option has a documented default)
# ---------------------------------------------------------------------------
option(LIFTMPC_PORTABLE "Build without -march=native (portable binaries)" OFF)
option(LIFTMPC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(LIFTMPC_BUILD_BENCH "Build liftmpc-bench" ON)
option(LIFTMPC_BUILD_DDS "Build the Fast DDS service, client library and CLI" ON)
option(LIFTMPC_BUILD_FIT "Build liftmpc-fit (Ceres)" ON)
option(LIFTMPC_FUZZ "Build the libFuzzer targets (clang; instruments every library, docs/fuzzing.md)" OFF)
option(LIFTMPC_WERROR "Turn warnings in the project's own code into errors (CI and development: .ci/run sets it)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings for the project's own code (docs/architecture.md, "Warnings"): every target
# below is a project target; third-party headers (Eigen, Ceres, Fast DDS, GTest, CLI11,
# pybind11) come in as system includes and the fastddsgen output is exempted in
# idl/CMakeLists.txt. -Wconversion without -Wsign-conversion: int/Eigen::Index sizes
# index std::vector everywhere, and a cast on each such index hides the real
# conversions rather than finding them. C++ only: the one C program (tests/ros2's
# Cyclone DDS peer and its idlc output) keeps -Wall -Wextra.
add_compile_options(-Wall -Wextra "$<$<COMPILE_LANGUAGE:CXX>:-Wshadow;-Wconversion;-Wno-sign-conversion>")
if(LIFTMPC_WERROR)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Werror>")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # g++ 12 -O3 false positives reported inside Eigen/AVX-512 and libstdc++ headers
    # after inlining (not in our code): kept visible, never fatal.
    add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Wno-error=maybe-uninitialized;-Wno-error=restrict>")
  endif()
endif()
if(LIFTMPC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LIFTMPC_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++), got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(NOT LIFTMPC_PORTABLE)
  add_compile_options($<$<CONFIG:Release,RelWithDebInfo>:-march=native>)
endif()

include(GNUInstallDirs)
# install() rules without COMPONENT belong to the runtime package (binaries, share/).
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)
include(cmake/version.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# ceres/jet.h is header-only: the online solver uses it for forward-mode AD
# without linking the (static) Ceres library.
find_path(LIFTMPC_CERES_INCLUDE_DIR ceres/jet.h REQUIRED)
add_library(liftmpc_jet INTERFACE)
target_include_directories(liftmpc_jet SYSTEM INTERFACE ${LIFTMPC_CERES_INCLUDE_DIR})
target_link_libraries(liftmpc_jet INTERFACE Eigen3::Eigen)

if(LIFTMPC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

# Each folder owns one part; a folder without a CMakeLists.txt is skipped.
set(_parts common models solver idl service client fit python fuzz)
if(LIFTMPC_BUILD_BENCH OR LIFTMPC_BUILD_TESTS)
  list(APPEND _parts tests/support)  # allocation counter, child-process launcher
endif()
if(LIFTMPC_BUILD_BENCH)
  list(APPEND _parts bench)
endif()
if(LIFTMPC_BUILD_TESTS)
  list(APPEND _parts tests)
endif()
foreach(dir ${_parts})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# ---------------------------------------------------------------------------
# Version, SDK install rules, Debian package (docs/sdk.md, docs/packaging.md)
# ---------------------------------------------------------------------------
target_link_libraries(liftmpc_types INTERFACE liftmpc_version)
foreach(t liftmpc-fit liftmpc-bench)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE liftmpc_version)
  endif()
endforeach()
include(cmake/install.cmake)
include(cmake/package.cmake)
