include(GoogleTest)

file(GLOB GOUGE_TEST_SOURCES CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)

if(GOUGE_TEST_SOURCES)
    add_executable(gouge_core_tests ${GOUGE_TEST_SOURCES})
    target_link_libraries(gouge_core_tests PRIVATE gouge_core gouge_io GTest::gtest_main)
    target_compile_definitions(gouge_core_tests PRIVATE GOUGE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    gtest_discover_tests(gouge_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS core)
endif()

# Service tests need server/service, which GOUGE_TESTS_ONLY (the sanitizer build) leaves out.
file(GLOB GOUGE_SERVICE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cpp)
if(GOUGE_SERVICE_TEST_SOURCES AND TARGET gouge_service)
    add_executable(gouge_service_tests ${GOUGE_SERVICE_TEST_SOURCES})
    target_link_libraries(gouge_service_tests PRIVATE gouge_service GTest::gtest_main)
    target_compile_definitions(gouge_service_tests PRIVATE GOUGE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    gtest_discover_tests(gouge_service_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS service)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python AND NOT GOUGE_TESTS_ONLY)
    add_test(NAME pytest
        COMMAND ${GOUGE_PYTHON} -m pytest -q ${CMAKE_SOURCE_DIR}/tests/python
        WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
    set_tests_properties(pytest PROPERTIES
        ENVIRONMENT "GOUGE_BUILD_DIR=${CMAKE_BINARY_DIR}"
        TIMEOUT 1800)
endif()

# The systemd unit, checked offline (no systemd needs to run).
find_program(GOUGE_SYSTEMD_ANALYZE systemd-analyze)
if(GOUGE_SYSTEMD_ANALYZE AND TARGET gouge-server)
    add_test(NAME service_unit
        COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_service_unit.sh $<TARGET_FILE:gouge-server>)
endif()

# The unit's sandbox, for real: the server started as the unit starts it,
# under its seccomp filter, mounts, user and capabilities (needs root and
# python3-seccomp; skipped without them).
if(TARGET gouge-server AND NOT GOUGE_TESTS_ONLY)
    add_test(NAME service_unit_sandbox
        COMMAND ${GOUGE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_unit_sandbox.py
                $<TARGET_FILE:gouge-server>)
    set_tests_properties(service_unit_sandbox PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
        LABELS deploy)
endif()
