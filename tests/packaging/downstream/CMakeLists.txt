# A project that uses an installed starcal (tests/packaging/install_test.sh builds it against a
# fresh `cmake --install` prefix only): all it needs is find_package + one target.
cmake_minimum_required(VERSION 3.20)
project(starcal_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(starcal 0.1 REQUIRED)
add_executable(map_pixels map_pixels.cc)
target_link_libraries(map_pixels PRIVATE starcal::starcal)
