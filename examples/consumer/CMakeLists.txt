# A program outside swarmcap's tree that uses the installed package:
#   cmake -S examples/consumer -B consumer-build -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build consumer-build && ./consumer-build/track_take TAKE_DIR
cmake_minimum_required(VERSION 3.25)
project(swarmcap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(swarmcap 0.1 REQUIRED)
add_executable(track_take main.cc)
target_link_libraries(track_take PRIVATE swarmcap::swarmcap)
