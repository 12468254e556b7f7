# A project outside cwm that uses its installed package (tests/package/run_consumer.cmake
# installs cwm, configures this against the prefix, builds and runs it).
cmake_minimum_required(VERSION 3.25)
project(cwm_consumer LANGUAGES CXX)
find_package(cwm 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cwm::model cwm::integrators)
