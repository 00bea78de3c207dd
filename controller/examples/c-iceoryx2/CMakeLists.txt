# The C controller example against the installed iceoryx2 C bindings (iceoryx2-c, v0.10).
#   cmake -S controller/examples/c -B target/c-controller -DCMAKE_PREFIX_PATH=<iceoryx2 install prefix>
#   cmake --build target/c-controller
cmake_minimum_required(VERSION 3.22)
project(resonant_eha_c_controller LANGUAGES C)

# iceoryx2-cConfigVersion.cmake accepts this version or any newer one.
find_package(iceoryx2-c 0.10 REQUIRED)

# The upstream examples link the static library; the shared one needs no rebuild after an update
# of iceoryx2 but must be found at run time (CMake sets the build tree's RPATH to it).
option(RESONANT_EHA_LINK_SHARED "link libiceoryx2_ffi_c.so instead of libiceoryx2_ffi_c.a" OFF)
if(RESONANT_EHA_LINK_SHARED)
    set(IOX2_C_TARGET iceoryx2-c::shared-lib)
else()
    set(IOX2_C_TARGET iceoryx2-c::static-lib)
endif()

add_executable(resonant_eha_controller_c controller.c)
set_target_properties(resonant_eha_controller_c PROPERTIES
    C_STANDARD 11
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF
)
target_compile_options(resonant_eha_controller_c PRIVATE
    $<$<C_COMPILER_ID:GNU,Clang,AppleClang>:-Wall -Wextra -Wpedantic>
)
# The bench's contract header: resonant_eha.h
target_include_directories(resonant_eha_controller_c PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../include)
target_link_libraries(resonant_eha_controller_c PRIVATE ${IOX2_C_TARGET} $<$<PLATFORM_ID:Linux>:m>)
