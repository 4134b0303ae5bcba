file(GLOB_RECURSE GOUGE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# Headers are included as "core/world.h", so the public include root is server/.
if(GOUGE_CORE_SOURCES)
    add_library(gouge_core STATIC ${GOUGE_CORE_SOURCES})
    target_include_directories(gouge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
    find_package(Threads REQUIRED)
    target_link_libraries(gouge_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
    # sqrt without errno: the contact loop's and the pairs' damping sqrt then vectorise
    # (nothing reads errno; IEEE sqrt is correctly rounded either way, so results do not change).
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/grains/contacts.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/grains/neighbours.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
else()
    # No sources yet (header-only so far): keep the target usable.
    add_library(gouge_core INTERFACE)
    target_include_directories(gouge_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
    target_link_libraries(gouge_core INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
endif()
