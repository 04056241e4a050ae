# Debian packages by CPack (docs/packaging.md):
#   cmake -S . -B build-deb -G Ninja -DLIFTMPC_PORTABLE=ON -DLIFTMPC_BUILD_TESTS=OFF
#   cmake --build build-deb && (cd build-deb && cpack -G DEB)
# (scripts/package.sh does exactly this) gives
#   liftmpc_<version>-1_<arch>.deb      binaries, systemd unit, share/liftmpc, docs, Python module
#   liftmpc-dev_<version>-1_<arch>.deb  the SDK: headers, static libraries, CMake package
# Both install with `apt install ./liftmpc_*.deb ./liftmpc-dev_*.deb`; the runtime
# dependencies are computed by dpkg-shlibdeps, the SDK's are the -dev packages below.
install(FILES ${PROJECT_SOURCE_DIR}/packaging/liftmpc-service.service
  DESTINATION lib/systemd/system COMPONENT runtime)

set(CPACK_PACKAGE_NAME liftmpc)
set(CPACK_PACKAGE_VENDOR "liftmpc")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "fast NMPC over Fast DDS with lifted implicit collocation integrators")
set(CPACK_PACKAGE_CONTACT "liftmpc maintainers <liftmpc@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_GROUPING ONE_PER_GROUP)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://localhost/liftmpc")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
if(LIFTMPC_PORTABLE)
  set(_liftmpc_isa "generic x86-64 / portable build")
else()
  set(_liftmpc_isa "built with -march=native: runs only on CPUs like the build machine's (use -DLIFTMPC_PORTABLE=ON)")
endif()

# liftmpc: the service, the client CLI, liftmpc-fit, liftmpc-bench.
set(CPACK_DEBIAN_MAIN_PACKAGE_NAME liftmpc)
set(CPACK_DEBIAN_MAIN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_MAIN_PACKAGE_RECOMMENDS "gnuplot-nox")
if(TARGET liftmpc_python)
  # the module is built for this Python minor version (python3-dev's)
  set(CPACK_DEBIAN_MAIN_PACKAGE_DEPENDS
    "python3 (>= ${LIFTMPC_PYTHON_VERSION}), python3 (<< 3.${LIFTMPC_PYTHON_NEXT_MINOR}), python3-numpy")
endif()
set(CPACK_DEBIAN_MAIN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/packaging/debian/postinst
  ${PROJECT_SOURCE_DIR}/packaging/debian/prerm
  ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_MAIN_DESCRIPTION
  "fast NMPC over Fast DDS (liftmpc-service, liftmpc-client, liftmpc-fit, liftmpc-bench)
 liftmpc-service solves optimal control problems defined at run time over DDS
 topics by real-time iterations with lifted implicit collocation integrators.
 Ships a systemd unit (not enabled), example OCPs and Fast DDS profiles in
 /usr/share/liftmpc. ${_liftmpc_isa}.")
# liftmpc-dev: what find_package(liftmpc) consumers compile against.
set(CPACK_DEBIAN_DEV_PACKAGE_NAME liftmpc-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
  "libeigen3-dev (>= 3.4), libceres-dev, nlohmann-json3-dev (>= 3), libfastrtps-dev (>= 2.9), libfastcdr-dev, cmake (>= 3.16)")
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_DESCRIPTION
  "liftmpc SDK: headers, static libraries and the CMake package
 find_package(liftmpc COMPONENTS types json models solver dds client): the
 in-process OcpSolver and the client library of liftmpc-service. ${_liftmpc_isa}.")

include(CPack)
cpack_add_component_group(main)
cpack_add_component_group(dev)
cpack_add_component(runtime DISPLAY_NAME "liftmpc binaries" GROUP main)
foreach(comp ${LIFTMPC_SDK_COMPONENTS})
  cpack_add_component(liftmpc_${comp} DISPLAY_NAME "liftmpc SDK: ${comp}" GROUP dev)
endforeach()

