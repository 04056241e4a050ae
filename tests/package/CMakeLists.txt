# The installed SDK and the Debian packages (docs/sdk.md, docs/packaging.md).
# Domain id 62 (the client consumer's clean timeout: no service there).
add_test(NAME package_sdk_consumers
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/sdk-test -DGENERATOR=${CMAKE_GENERATOR}
    -DDOMAIN_ID=62 -DVERSION=${PROJECT_VERSION} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_sdk.cmake)
set_tests_properties(package_sdk_consumers PROPERTIES TIMEOUT 600)

find_program(LIFTMPC_DPKG_DEB dpkg-deb)
if(LIFTMPC_DPKG_DEB)
  add_test(NAME package_deb
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_check.sh ${PROJECT_BINARY_DIR}
      ${CMAKE_CURRENT_BINARY_DIR}/deb-test ${PROJECT_VERSION} ${CMAKE_CPACK_COMMAND}
      $<IF:$<TARGET_EXISTS:liftmpc_python>,with-python,no-python>)
  set_tests_properties(package_deb PROPERTIES TIMEOUT 600)
endif()
