# A small project that uses an installed guidepath through find_package.
cmake_minimum_required(VERSION 3.20)
project(guidepath_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(guidepath REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE guidepath::common)
