cmake_minimum_required(VERSION 3.21)
project(guidepath VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GUIDEPATH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GUIDEPATH_BUILD_BENCH "Build the Google Benchmark programs in bench/" OFF)
option(GUIDEPATH_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(GUIDEPATH_WERROR "Treat warnings as errors" OFF)
option(GUIDEPATH_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings for our own targets only (never for consumers of the package).
set(GUIDEPATH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wcast-align -Woverloaded-virtual -Wimplicit-fallthrough)
if(GUIDEPATH_WERROR)
  list(APPEND GUIDEPATH_WARNINGS -Werror)
endif()
if(GUIDEPATH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(GUIDEPATH_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(cmake/GuidepathLibrary.cmake)

find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)

add_subdirectory(src/common)
# src/gen and src/decode join as their issues land
add_subdirectory(src/gen)
add_subdirectory(src/render)
add_subdirectory(src/decode)
add_subdirectory(src/verify)
add_subdirectory(src/app)

if(GUIDEPATH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GUIDEPATH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GUIDEPATH_FUZZ)
  add_subdirectory(fuzz)
endif()

# --- install and CMake package ---------------------------------------------
include(CMakePackageConfigHelpers)
install(EXPORT guidepathTargets NAMESPACE guidepath::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/guidepath)
configure_package_config_file(cmake/guidepathConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/guidepathConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/guidepath)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/guidepathConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/guidepathConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/guidepathConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/guidepath)
install(DIRECTORY templates/ DESTINATION ${CMAKE_INSTALL_DATADIR}/guidepath/templates)
