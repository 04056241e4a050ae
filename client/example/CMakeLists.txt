# A minimal consumer of the installed liftmpc package:
#   cmake -S client/example -B build-example -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.16)
project(liftmpc_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(liftmpc 0.1 REQUIRED COMPONENTS client)
message(STATUS "liftmpc ${liftmpc_VERSION} from ${liftmpc_DIR}")
add_executable(liftmpc-example main.cpp)
target_link_libraries(liftmpc-example PRIVATE liftmpc::client)
