# liftmpc::models: the model interface, the models and the registry.
file(GLOB LIFTMPC_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/expression/*.cpp)
add_library(liftmpc_models STATIC ${LIFTMPC_MODEL_SOURCES})
add_library(liftmpc::models ALIAS liftmpc_models)
target_include_directories(liftmpc_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The runtime interface (liftmpc/model.hpp) has no Ceres or Eigen; ceres/jet.h is
# used by the compiled models' adapter (liftmpc/model_adapter.hpp) only.
target_link_libraries(liftmpc_models PRIVATE liftmpc_jet)
# The wire form of a carried model (ModelDefinition) is in liftmpc/types.hpp.
target_link_libraries(liftmpc_models PUBLIC liftmpc_types)
