if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_main.cpp)
    add_executable(gouge-bench bench_main.cpp)
    target_link_libraries(gouge-bench PRIVATE gouge_core gouge_io)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/demo_main.cpp)
    add_executable(gouge-demo demo_main.cpp)
    target_link_libraries(gouge-demo PRIVATE gouge_core gouge_io)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server_main.cpp AND TARGET gouge_service)
    add_executable(gouge-server server_main.cpp)
    target_link_libraries(gouge-server PRIVATE gouge_service)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/service_bench_main.cpp AND TARGET gouge_service)
    add_executable(gouge-service-bench service_bench_main.cpp)
    target_link_libraries(gouge-service-bench PRIVATE gouge_service)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fluid_interval_main.cpp)
    add_executable(gouge-fluid-interval fluid_interval_main.cpp)
    target_link_libraries(gouge-fluid-interval PRIVATE gouge_core gouge_io)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp AND TARGET gouge_service)
    add_executable(gouge-replay replay_main.cpp)
    target_link_libraries(gouge-replay PRIVATE gouge_service)
endif()
