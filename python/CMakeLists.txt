# liftmpc Python package (docs/python.md): the pybind11 module liftmpc._core over
# liftmpc::client and liftmpc/__init__.py. Built into <build>/python/liftmpc
# (PYTHONPATH=<build>/python), installed into lib/python3/dist-packages/liftmpc
# (Debian's path for python3 modules). Needs pybind11-dev, python3-dev, python3-numpy.
option(LIFTMPC_BUILD_PYTHON "Build the Python bindings of the client (pybind11)" ON)
if(NOT LIFTMPC_BUILD_PYTHON OR NOT TARGET liftmpc_client OR NOT TARGET liftmpc_json)
  return()
endif()
# Debian's python3 (what the package depends on and python3-numpy is built for), not
# whatever python3 comes first on PATH; -DPython3_EXECUTABLE=... overrides.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python of the liftmpc bindings")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "liftmpc Python bindings: skipped (needs pybind11-dev and python3-dev)")
  return()
endif()
pybind11_add_module(liftmpc_python MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(liftmpc_python PRIVATE liftmpc_client liftmpc_json)
set_target_properties(liftmpc_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/liftmpc)
configure_file(liftmpc/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/liftmpc/__init__.py COPYONLY)
set(LIFTMPC_PYTHONPATH ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL "PYTHONPATH of the built liftmpc package")
math(EXPR _next_minor "${Python3_VERSION_MINOR} + 1")
set(LIFTMPC_PYTHON_NEXT_MINOR ${_next_minor} CACHE INTERNAL "")
set(LIFTMPC_PYTHON_VERSION ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} CACHE INTERNAL "")
set(LIFTMPC_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "the Python the bindings are built for")
set(LIFTMPC_PYTHON_DIR lib/python3/dist-packages/liftmpc)
install(TARGETS liftmpc_python LIBRARY DESTINATION ${LIFTMPC_PYTHON_DIR} COMPONENT runtime)
install(FILES liftmpc/__init__.py DESTINATION ${LIFTMPC_PYTHON_DIR} COMPONENT runtime)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/liftmpc/python COMPONENT runtime)
