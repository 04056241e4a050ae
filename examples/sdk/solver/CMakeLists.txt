# In-process consumer of the installed liftmpc SDK: loads an OCP from its JSON
# form and runs RTI steps with liftmpc::OcpSolver (no DDS, no service).
#   cmake -S <this folder> -B build -DCMAKE_PREFIX_PATH=<install prefix>   (none for /usr)
#   cmake --build build && build/liftmpc-solver-example /usr/share/liftmpc/examples/delta_robot.json
cmake_minimum_required(VERSION 3.16)
project(liftmpc_solver_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(liftmpc 0.1 REQUIRED COMPONENTS solver json)
message(STATUS "liftmpc ${liftmpc_VERSION} from ${liftmpc_DIR}")
add_executable(liftmpc-solver-example main.cpp)
target_link_libraries(liftmpc-solver-example PRIVATE liftmpc::solver liftmpc::json)
