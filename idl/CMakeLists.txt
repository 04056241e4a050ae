# liftmpc_dds: the wire contract (idl/liftmpc.idl -> generated Fast DDS types,
# generated at build time in the build tree, never committed), the conversion
# to/from the plain structs, and participant creation (loopback transports,
# XML profiles, QoS per topic). Used by service/, client/, tests and bench.
if(NOT LIFTMPC_BUILD_DDS)
  return()
endif()
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(_idl ${CMAKE_CURRENT_SOURCE_DIR}/liftmpc.idl)
set(_gen_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(_gen_dir ${_gen_root}/liftmpc/msg)
set(_gen_src ${_gen_dir}/liftmpc.cxx ${_gen_dir}/liftmpcPubSubTypes.cxx)
set(_gen_hdr ${_gen_dir}/liftmpc.h ${_gen_dir}/liftmpcPubSubTypes.h)
# One fastddsgen call for all IDL files (each call costs 2-3 s of JVM start-up).
# cmake/run_fastddsgen.cmake checks that every output was written (and retries).
add_custom_command(
  OUTPUT ${_gen_src} ${_gen_hdr}
  COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL=${_idl} -DOUT_DIR=${_gen_dir}
          "-DOUTPUTS=${_gen_src};${_gen_hdr}" -P ${PROJECT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
  DEPENDS ${_idl} ${PROJECT_SOURCE_DIR}/cmake/run_fastddsgen.cmake
  COMMENT "fastddsgen: generating liftmpc::msg types from liftmpc.idl"
  VERBATIM)

# fastddsgen's output is not our code: none of the project's extra warnings, never -Werror.
set_source_files_properties(${_gen_src} PROPERTIES COMPILE_OPTIONS "-Wno-shadow;-Wno-conversion;-Wno-error")
add_library(liftmpc_dds STATIC ${_gen_src} ${_gen_hdr} src/convert.cpp src/participant.cpp src/safe_type_support.cpp src/shm_linger.cpp src/participant_ids.cpp)
add_library(liftmpc::dds ALIAS liftmpc_dds)
target_include_directories(liftmpc_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(liftmpc_dds SYSTEM PUBLIC ${_gen_root})
target_link_libraries(liftmpc_dds PUBLIC liftmpc_types fastrtps fastcdr PRIVATE tinyxml2::tinyxml2)
# Where the shipped XML profiles live (tests, docs).
set(LIFTMPC_PROFILES_DIR ${PROJECT_SOURCE_DIR}/profiles CACHE INTERNAL "shipped Fast DDS XML profiles")
