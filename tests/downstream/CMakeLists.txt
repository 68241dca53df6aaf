# A tiny downstream project: proves that the installed package exports gdem::gdem.
cmake_minimum_required(VERSION 3.25)
project(gdem_downstream LANGUAGES CXX)
find_package(gdem 0.1 REQUIRED)
add_executable(downstream_check main.cpp)
target_link_libraries(downstream_check PRIVATE gdem::gdem)
