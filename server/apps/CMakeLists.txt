if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_main.cpp)
    add_executable(gouge-bench bench_main.cpp)
    target_link_libraries(gouge-bench PRIVATE gouge_core gouge_io)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/demo_main.cpp)
    add_executable(gouge-demo demo_main.cpp)
    target_link_libraries(gouge-demo PRIVATE gouge_core gouge_io)
endif()
