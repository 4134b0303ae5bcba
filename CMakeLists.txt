cmake_minimum_required(VERSION 3.25)
project(gouge VERSION 0.1.0 LANGUAGES C CXX)  # C is needed by HDF5's CMake/compiler checks

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
    set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(GOUGE_NATIVE "Compile for this machine (-march=native, generic tuning)" ON)
option(GOUGE_WERROR "Treat warnings as errors" OFF)
option(GOUGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GOUGE_TSAN "Build with ThreadSanitizer (the threaded step and the service's threads)" OFF)
option(GOUGE_TESTS_ONLY "Only build server/core, server/io and tests" OFF)
set(GOUGE_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter used for the Python tests")

add_compile_options(-Wall -Wextra -Wpedantic)
if(GOUGE_NATIVE)
    # The machine's instructions with generic scheduling: Debian's GCC 12
    # knows no core newer than Zen 3 and tunes a newer one as a Zen 3, which
    # measured 1.09-1.16x slower than generic tuning on a Zen 5, with the
    # same bits (docs/decisions.md, "Generic tuning").
    add_compile_options(-march=native -mtune=generic)
endif()
if(GOUGE_WERROR)
    add_compile_options(-Werror)
endif()
if(GOUGE_SANITIZE)
    set(GOUGE_SANITIZE_FLAGS
        -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
    add_compile_options(${GOUGE_SANITIZE_FLAGS})
    add_link_options(${GOUGE_SANITIZE_FLAGS})
endif()

if(GOUGE_TSAN)
    if(GOUGE_SANITIZE)
        message(FATAL_ERROR "GOUGE_TSAN and GOUGE_SANITIZE (ASan) cannot be combined: build them apart")
    endif()
    set(GOUGE_TSAN_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
    add_compile_options(${GOUGE_TSAN_FLAGS})
    add_link_options(${GOUGE_TSAN_FLAGS})
endif()

enable_testing()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)

if(GOUGE_TESTS_ONLY)
    set(GOUGE_SUBDIRS server/core server/io tests)
else()
    set(GOUGE_SUBDIRS server/core server/io server/service server/apps tests)
endif()

foreach(dir IN LISTS GOUGE_SUBDIRS)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
        add_subdirectory(${dir})
    endif()
endforeach()
