file(GLOB GOUGE_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

if(GOUGE_IO_SOURCES)
    add_library(gouge_io STATIC ${GOUGE_IO_SOURCES})
    target_link_libraries(gouge_io PUBLIC gouge_core)
else()
    # No sources yet: keep the target usable for apps and tests.
    add_library(gouge_io INTERFACE)
    target_link_libraries(gouge_io INTERFACE gouge_core)
endif()

# The run file (run_file.cpp) is HDF5.
find_package(HDF5 REQUIRED COMPONENTS C)
if(TARGET gouge_io AND GOUGE_IO_SOURCES)
    target_link_libraries(gouge_io PUBLIC HDF5::HDF5)
endif()
