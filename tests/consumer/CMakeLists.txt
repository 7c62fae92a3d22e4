# A project that uses smctune as an installed package, as a user's would. Built and run by the
# consumer_test of the suite (tests/consumer/run.cmake) against `cmake --install`'s output.
cmake_minimum_required(VERSION 3.20)
project(smctune_consumer LANGUAGES CXX)
find_package(smctune 0.1 CONFIG REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE smctune::smctune)
