# The ZeroMQ service: protocol (generated from proto/gouge.proto into the
# build tree), command processing, threads and sockets.
find_package(Protobuf REQUIRED)
find_package(cppzmq REQUIRED)
find_package(Threads REQUIRED)

set(GOUGE_PROTO ${CMAKE_SOURCE_DIR}/proto/gouge.proto)
set(GOUGE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${GOUGE_PROTO_OUT})

add_library(gouge_proto STATIC ${GOUGE_PROTO})
protobuf_generate(TARGET gouge_proto LANGUAGE cpp APPEND_PATH
    IMPORT_DIRS ${CMAKE_SOURCE_DIR}/proto
    PROTOC_OUT_DIR ${GOUGE_PROTO_OUT})
target_include_directories(gouge_proto PUBLIC ${GOUGE_PROTO_OUT})
target_link_libraries(gouge_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(gouge_proto PRIVATE -w)

# Python bindings: generated at build time into the client package (ignored by
# git) and into the build tree, so the client finds them either way.
set(GOUGE_PY_PROTO_DIR ${CMAKE_SOURCE_DIR}/client_py/gouge/_proto)
add_custom_command(
    OUTPUT ${GOUGE_PY_PROTO_DIR}/gouge_pb2.py ${CMAKE_BINARY_DIR}/python/gouge_pb2.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GOUGE_PY_PROTO_DIR} ${CMAKE_BINARY_DIR}/python
    COMMAND protobuf::protoc -I${CMAKE_SOURCE_DIR}/proto --python_out=${GOUGE_PY_PROTO_DIR} ${GOUGE_PROTO}
    COMMAND protobuf::protoc -I${CMAKE_SOURCE_DIR}/proto --python_out=${CMAKE_BINARY_DIR}/python ${GOUGE_PROTO}
    COMMAND ${CMAKE_COMMAND} -E touch ${GOUGE_PY_PROTO_DIR}/__init__.py
    DEPENDS ${GOUGE_PROTO}
    COMMENT "Generating Python protocol bindings")
add_custom_target(gouge_proto_python ALL
    DEPENDS ${GOUGE_PY_PROTO_DIR}/gouge_pb2.py ${CMAKE_BINARY_DIR}/python/gouge_pb2.py)

file(GLOB GOUGE_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gouge_service STATIC ${GOUGE_SERVICE_SOURCES})
target_link_libraries(gouge_service PUBLIC gouge_core gouge_io gouge_proto cppzmq Threads::Threads)
target_compile_definitions(gouge_service PRIVATE GOUGE_VERSION="${PROJECT_VERSION}")
