cmake_minimum_required(VERSION 3.18)

project(armpose_client_cpp VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
set(ARMPOSE_PROTO_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../proto" CACHE PATH
    "Import root of the .proto files (stubs are generated from armpose/v1/*.proto under it)")
# Tests are on when this is the top-level project, off when consumed (add_subdirectory /
# FetchContent), so a consumer never needs GoogleTest. ARMPOSE_CLIENT_BUILD_TESTS is the
# same switch under the name consumers expect; either one turns them on.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(_armpose_top_level ON)
else()
  set(_armpose_top_level OFF)
endif()
option(ARMPOSE_BUILD_TESTS "Build the GoogleTest test executables" ${_armpose_top_level})
option(ARMPOSE_CLIENT_BUILD_TESTS "Alias of ARMPOSE_BUILD_TESTS" OFF)
option(ARMPOSE_CLIENT_INSTALL "Generate install rules and the armpose_client CMake package" ${_armpose_top_level})
option(ARMPOSE_BUILD_EXAMPLES "Build the armpose_example program" ${_armpose_top_level})
if(ARMPOSE_CLIENT_BUILD_TESTS)
  set(ARMPOSE_BUILD_TESTS ON)
endif()
option(ARMPOSE_USE_PKGCONFIG "Skip find_package(gRPC CONFIG) and use pkg-config grpc++/protobuf" OFF)
set(ARMPOSE_SERVER "" CACHE STRING
    "host:port of the ArmPose server baked into the ctest environment (empty: ctest passes its own ARMPOSE_SERVER env var through)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(Threads REQUIRED)

# ---------------------------------------------------------------------------
# protobuf + gRPC (Debian 12: libprotobuf-dev 3.21, libgrpc++-dev 1.51)
# Everything below links the two interface targets armpose::protobuf and
# armpose::grpcpp, whichever way they were found.
# ---------------------------------------------------------------------------
add_library(armpose_deps_protobuf INTERFACE)
add_library(armpose::protobuf ALIAS armpose_deps_protobuf)
add_library(armpose_deps_grpcpp INTERFACE)
add_library(armpose::grpcpp ALIAS armpose_deps_grpcpp)

set(_armpose_found_via "")
if(NOT ARMPOSE_USE_PKGCONFIG)
  # gRPC's CMake config runs find_package(Protobuf) (CMake's FindProtobuf) itself.
  find_package(gRPC CONFIG QUIET)
  if(gRPC_FOUND AND TARGET gRPC::grpc++ AND TARGET protobuf::libprotobuf)
    target_link_libraries(armpose_deps_protobuf INTERFACE protobuf::libprotobuf)
    target_link_libraries(armpose_deps_grpcpp INTERFACE gRPC::grpc++ armpose_deps_protobuf)
    set(_armpose_protobuf_version "${Protobuf_VERSION}")
    set(_armpose_grpc_version "${gRPC_VERSION}")
    set(_armpose_wkt_include_dirs ${Protobuf_INCLUDE_DIRS})
    set(_armpose_found_via "CMake config (gRPCConfig.cmake + FindProtobuf)")
    set(ARMPOSE_DEPS_VIA "config")  # read by the installed armpose_clientConfig.cmake
  endif()
endif()

if(NOT _armpose_found_via)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ARMPOSE_PC_PROTOBUF REQUIRED IMPORTED_TARGET protobuf)
  pkg_check_modules(ARMPOSE_PC_GRPCPP REQUIRED IMPORTED_TARGET grpc++)
  target_link_libraries(armpose_deps_protobuf INTERFACE PkgConfig::ARMPOSE_PC_PROTOBUF Threads::Threads)
  target_link_libraries(armpose_deps_grpcpp INTERFACE PkgConfig::ARMPOSE_PC_GRPCPP armpose_deps_protobuf)
  set(_armpose_protobuf_version "${ARMPOSE_PC_PROTOBUF_VERSION}")
  set(_armpose_grpc_version "${ARMPOSE_PC_GRPCPP_VERSION}")
  pkg_get_variable(_armpose_pc_pb_includedir protobuf includedir)
  set(_armpose_wkt_include_dirs ${ARMPOSE_PC_PROTOBUF_INCLUDE_DIRS} ${_armpose_pc_pb_includedir})
  set(_armpose_found_via "pkg-config (grpc++, protobuf)")
  set(ARMPOSE_DEPS_VIA "pkgconfig")
endif()

# protoc and grpc_cpp_plugin must come from the SAME protobuf/gRPC as the
# libraries: generated C++ refuses to compile against another protobuf version.
# (Do not point this at grpcio-tools' protoc: it bundles a much newer protobuf.)
if(NOT ARMPOSE_PROTOC AND Protobuf_PROTOC_EXECUTABLE)
  set(ARMPOSE_PROTOC "${Protobuf_PROTOC_EXECUTABLE}" CACHE FILEPATH "protoc matching the protobuf library")
endif()
find_program(ARMPOSE_PROTOC NAMES protoc PATHS /usr/bin)
find_program(ARMPOSE_GRPC_CPP_PLUGIN NAMES grpc_cpp_plugin PATHS /usr/bin)
if(NOT ARMPOSE_PROTOC)
  message(FATAL_ERROR "protoc not found (Debian: apt-get install protobuf-compiler)")
endif()
if(NOT ARMPOSE_GRPC_CPP_PLUGIN)
  message(FATAL_ERROR "grpc_cpp_plugin not found (Debian: apt-get install protobuf-compiler-grpc)")
endif()

execute_process(COMMAND "${ARMPOSE_PROTOC}" --version
                OUTPUT_VARIABLE _armpose_protoc_out OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE _armpose_protoc_rc)
string(REGEX MATCH "[0-9]+(\\.[0-9]+)+" _armpose_protoc_version "${_armpose_protoc_out}")
# protoc 3.21.12 <-> libprotobuf 3.21.12 ; protoc 25.1 <-> libprotobuf 4.25.1:
# compare the last two components.
string(REGEX MATCH "[0-9]+\\.[0-9]+$" _armpose_protoc_tail "${_armpose_protoc_version}")
string(REGEX MATCH "[0-9]+\\.[0-9]+$" _armpose_libpb_tail "${_armpose_protobuf_version}")
if(_armpose_protoc_tail AND _armpose_libpb_tail AND NOT _armpose_protoc_tail STREQUAL _armpose_libpb_tail)
  message(FATAL_ERROR
    "protoc ${ARMPOSE_PROTOC} is version ${_armpose_protoc_version} but libprotobuf is "
    "${_armpose_protobuf_version}; generated code would not compile. "
    "Pass -DARMPOSE_PROTOC=/path/to/matching/protoc.")
endif()

message(STATUS "ArmPose: protobuf ${_armpose_protobuf_version}, gRPC ${_armpose_grpc_version} via ${_armpose_found_via}")
message(STATUS "ArmPose: protoc ${ARMPOSE_PROTOC} (${_armpose_protoc_version}), plugin ${ARMPOSE_GRPC_CPP_PLUGIN}")

# ---------------------------------------------------------------------------
# Stub generation: ${ARMPOSE_PROTO_DIR}/armpose/v1/*.proto -> ${build}/generated
# Include as  #include "armpose/v1/<name>.pb.h" / "armpose/v1/<name>.grpc.pb.h"
# ---------------------------------------------------------------------------
get_filename_component(ARMPOSE_PROTO_DIR_ABS "${ARMPOSE_PROTO_DIR}" ABSOLUTE)
file(GLOB ARMPOSE_PROTO_FILES CONFIGURE_DEPENDS "${ARMPOSE_PROTO_DIR_ABS}/armpose/v1/*.proto")
list(SORT ARMPOSE_PROTO_FILES)
if(NOT ARMPOSE_PROTO_FILES)
  message(FATAL_ERROR
    "No .proto files found in ${ARMPOSE_PROTO_DIR_ABS}/armpose/v1/. "
    "Set -DARMPOSE_PROTO_DIR=<import root containing armpose/v1/*.proto>.")
endif()
message(STATUS "ArmPose: protos from ${ARMPOSE_PROTO_DIR_ABS}: ${ARMPOSE_PROTO_FILES}")

set(ARMPOSE_GEN_DIR "${CMAKE_CURRENT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${ARMPOSE_GEN_DIR}")

# Well-known types (google/protobuf/*.proto) import path, when not built into protoc's default.
set(_armpose_protoc_includes "-I${ARMPOSE_PROTO_DIR_ABS}")
foreach(_dir IN LISTS _armpose_wkt_include_dirs)
  if(EXISTS "${_dir}/google/protobuf/timestamp.proto")
    list(APPEND _armpose_protoc_includes "-I${_dir}")
    break()
  endif()
endforeach()

set(ARMPOSE_GEN_SRCS "")
set(ARMPOSE_GEN_HDRS "")
foreach(_proto IN LISTS ARMPOSE_PROTO_FILES)
  file(RELATIVE_PATH _rel "${ARMPOSE_PROTO_DIR_ABS}" "${_proto}")   # armpose/v1/x.proto
  string(REGEX REPLACE "\\.proto$" "" _stem "${_rel}")               # armpose/v1/x
  set(_outs
    "${ARMPOSE_GEN_DIR}/${_stem}.pb.cc"
    "${ARMPOSE_GEN_DIR}/${_stem}.pb.h"
    "${ARMPOSE_GEN_DIR}/${_stem}.grpc.pb.cc"
    "${ARMPOSE_GEN_DIR}/${_stem}.grpc.pb.h")
  add_custom_command(
    OUTPUT ${_outs}
    COMMAND "${ARMPOSE_PROTOC}"
            ${_armpose_protoc_includes}
            "--cpp_out=${ARMPOSE_GEN_DIR}"
            "--grpc_out=${ARMPOSE_GEN_DIR}"
            "--plugin=protoc-gen-grpc=${ARMPOSE_GRPC_CPP_PLUGIN}"
            "${_rel}"
    WORKING_DIRECTORY "${ARMPOSE_PROTO_DIR_ABS}"
    # any proto may import any other one in the directory
    DEPENDS ${ARMPOSE_PROTO_FILES} "${ARMPOSE_PROTOC}" "${ARMPOSE_GRPC_CPP_PLUGIN}"
    COMMENT "protoc (C++ + gRPC) ${_rel}"
    VERBATIM)
  list(APPEND ARMPOSE_GEN_SRCS "${ARMPOSE_GEN_DIR}/${_stem}.pb.cc" "${ARMPOSE_GEN_DIR}/${_stem}.grpc.pb.cc")
  list(APPEND ARMPOSE_GEN_HDRS "${ARMPOSE_GEN_DIR}/${_stem}.pb.h" "${ARMPOSE_GEN_DIR}/${_stem}.grpc.pb.h")
endforeach()

add_library(armpose_proto STATIC ${ARMPOSE_GEN_SRCS} ${ARMPOSE_GEN_HDRS})
target_include_directories(armpose_proto PUBLIC "$<BUILD_INTERFACE:${ARMPOSE_GEN_DIR}>" "$<INSTALL_INTERFACE:include>")
target_link_libraries(armpose_proto PUBLIC armpose::grpcpp armpose::protobuf Threads::Threads)
# Generated code is not ours to lint.
set_target_properties(armpose_proto PROPERTIES CXX_CLANG_TIDY "" CXX_CPPCHECK "")

# ---------------------------------------------------------------------------
# Client library: include/armpose/*.h (public API), src/*.cpp
# ---------------------------------------------------------------------------
# nlohmann-json (Debian: nlohmann-json3-dev, header only) reads requests written in the
# JSON schema of `armpose solve` / tests/vectors (include/armpose/json_request.h).
find_package(nlohmann_json 3.2 REQUIRED)
file(GLOB ARMPOSE_CLIENT_SRCS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
if(ARMPOSE_CLIENT_SRCS)
  add_library(armpose_client ${ARMPOSE_CLIENT_SRCS})
  target_include_directories(armpose_client
    PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>" "$<INSTALL_INTERFACE:include>"
    PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_link_libraries(armpose_client PUBLIC armpose_proto nlohmann_json::nlohmann_json)
else()
  # No sources yet: header-only placeholder so dependants can link it already.
  add_library(armpose_client INTERFACE)
  target_include_directories(armpose_client INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_link_libraries(armpose_client INTERFACE armpose_proto)
endif()
add_library(armpose::client ALIAS armpose_client)

# ---------------------------------------------------------------------------
# Example: armpose_example [--server host:port] request.json
# ---------------------------------------------------------------------------
if(ARMPOSE_BUILD_EXAMPLES)
  add_executable(armpose_example "${CMAKE_CURRENT_SOURCE_DIR}/examples/armpose_example.cpp")
  target_link_libraries(armpose_example PRIVATE armpose_client)
endif()

# ---------------------------------------------------------------------------
# Tests: every tests/*.cpp is linked into one GoogleTest executable.
# Tests read the server address from the env var ARMPOSE_SERVER (host:port),
# see tests/support/armpose_test_env.h.
# ---------------------------------------------------------------------------
if(ARMPOSE_BUILD_TESTS)
  enable_testing()
  file(GLOB ARMPOSE_TEST_SRCS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp")
  if(ARMPOSE_TEST_SRCS)
    find_package(GTest REQUIRED)   # Debian: libgtest-dev (ships GTestConfig.cmake + static libs)
    include(GoogleTest)
    add_executable(armpose_client_tests ${ARMPOSE_TEST_SRCS})
    target_include_directories(armpose_client_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/tests/support")
    target_link_libraries(armpose_client_tests PRIVATE armpose_client GTest::gtest_main Threads::Threads)
    # The shared test vectors (tools/gen_vectors.py); override with env ARMPOSE_VECTORS_DIR.
    set(ARMPOSE_VECTORS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../tests/vectors" CACHE PATH
        "Folder of the shared JSON test vectors")
    get_filename_component(_armpose_vectors_abs "${ARMPOSE_VECTORS_DIR}" ABSOLUTE)
    target_compile_definitions(armpose_client_tests PRIVATE "ARMPOSE_VECTORS_DIR=\"${_armpose_vectors_abs}\"")
    set(_armpose_test_props "")
    if(ARMPOSE_SERVER)
      set(_armpose_test_props PROPERTIES ENVIRONMENT "ARMPOSE_SERVER=${ARMPOSE_SERVER}")
    endif()
    # PRE_TEST: list the tests when ctest runs, not as a post-build step.
    gtest_discover_tests(armpose_client_tests DISCOVERY_MODE PRE_TEST ${_armpose_test_props})
  else()
    message(STATUS "ArmPose: no tests/*.cpp yet, no test executable")
  endif()
endif()

# ---------------------------------------------------------------------------
# Install + export: cmake --install <build> --prefix P, then in a consumer
#   find_package(armpose_client CONFIG REQUIRED)   # CMAKE_PREFIX_PATH=P
#   target_link_libraries(app PRIVATE armpose::client)
# Installs the libraries, include/armpose/*.h, the generated include/armpose/v1/*.pb.h
# and lib/cmake/armpose_client/ (targets + a config that finds protobuf/gRPC the way
# this build did). Targets: armpose::client, armpose::proto.
# ---------------------------------------------------------------------------
if(ARMPOSE_CLIENT_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set_target_properties(armpose_client PROPERTIES EXPORT_NAME client)
  set_target_properties(armpose_proto PROPERTIES EXPORT_NAME proto)
  set_target_properties(armpose_deps_protobuf PROPERTIES EXPORT_NAME deps_protobuf)
  set_target_properties(armpose_deps_grpcpp PROPERTIES EXPORT_NAME deps_grpcpp)
  set(ARMPOSE_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/armpose_client")
  install(TARGETS armpose_client armpose_proto armpose_deps_protobuf armpose_deps_grpcpp
          EXPORT armpose_clientTargets
          ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
          LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
          RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/armpose" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
          FILES_MATCHING PATTERN "*.h")
  install(FILES ${ARMPOSE_GEN_HDRS} DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/armpose/v1")
  install(EXPORT armpose_clientTargets NAMESPACE armpose:: DESTINATION "${ARMPOSE_CMAKE_DIR}")
  configure_package_config_file("${CMAKE_CURRENT_SOURCE_DIR}/cmake/armpose_clientConfig.cmake.in"
    "${CMAKE_CURRENT_BINARY_DIR}/armpose_clientConfig.cmake" INSTALL_DESTINATION "${ARMPOSE_CMAKE_DIR}")
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/armpose_clientConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/armpose_clientConfig.cmake"
                "${CMAKE_CURRENT_BINARY_DIR}/armpose_clientConfigVersion.cmake"
          DESTINATION "${ARMPOSE_CMAKE_DIR}")
endif()
