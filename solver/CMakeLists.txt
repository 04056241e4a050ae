# The numerical core, one static library per part so that each builds alone:
#   liftmpc_integrators  collocation tableaus and the five integrator schemes
#   liftmpc_qp           the dense QP solver
#   liftmpc_ocp          OCP validation and the benchmark problems
#   liftmpc_solver       multiple shooting, condensing, RTI / SQP (links all of the above)
set(_inc ${CMAKE_CURRENT_SOURCE_DIR}/include)
function(liftmpc_solver_part name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cpp)
  if(_src)
    add_library(${name} STATIC ${_src})
    target_include_directories(${name} PUBLIC ${_inc})
    target_link_libraries(${name} PUBLIC ${ARGN})
  endif()
endfunction()
liftmpc_solver_part(liftmpc_integrators integrators liftmpc_models liftmpc_types Eigen3::Eigen)
liftmpc_solver_part(liftmpc_qp qp liftmpc_types Eigen3::Eigen)
liftmpc_solver_part(liftmpc_ocp ocp liftmpc_models liftmpc_types Eigen3::Eigen)
if(TARGET liftmpc_integrators AND TARGET liftmpc_qp AND TARGET liftmpc_ocp)
  liftmpc_solver_part(liftmpc_solver rti liftmpc_integrators liftmpc_qp liftmpc_ocp liftmpc_types)
endif()
