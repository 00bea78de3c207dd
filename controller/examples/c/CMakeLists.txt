# The C and C++ examples on the runner's C ABI (libresonant_eha, built by controller/ffi):
#   cargo build --release -p controller-ffi
#   cmake -S controller/examples/c -B target/c-examples && cmake --build target/c-examples
#   ./target/release/hil run --controller-cmd ./target/c-examples/c_friction_compensation
# (The workspace's tests build both with cc and c++ directly: tests/tests/c_abi.rs.)
cmake_minimum_required(VERSION 3.16)
project(resonant_eha_examples LANGUAGES C CXX)

set(RESONANT_EHA_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." CACHE PATH "the repository")
set(RESONANT_EHA_LIB_DIR "${RESONANT_EHA_ROOT}/target/release" CACHE PATH "where libresonant_eha is")
# The static library by default: the programs then run without LD_LIBRARY_PATH.
option(RESONANT_EHA_LINK_SHARED "link libresonant_eha.so instead of libresonant_eha.a" OFF)
if(RESONANT_EHA_LINK_SHARED)
    find_library(RESONANT_EHA_LIB resonant_eha PATHS "${RESONANT_EHA_LIB_DIR}" NO_DEFAULT_PATH REQUIRED)
else()
    find_library(RESONANT_EHA_LIB libresonant_eha.a PATHS "${RESONANT_EHA_LIB_DIR}" NO_DEFAULT_PATH REQUIRED)
endif()
find_package(Threads REQUIRED)

add_executable(c_friction_compensation friction_compensation.c)
set_target_properties(c_friction_compensation PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
add_executable(cpp_friction_compensation friction_compensation.cpp)
set_target_properties(cpp_friction_compensation PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
foreach(example c_friction_compensation cpp_friction_compensation)
    target_include_directories(${example} PRIVATE "${RESONANT_EHA_ROOT}/controller/include")
    target_link_libraries(${example} PRIVATE "${RESONANT_EHA_LIB}" Threads::Threads ${CMAKE_DL_LIBS} m rt util)
    target_compile_options(${example} PRIVATE $<$<C_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
endforeach()
