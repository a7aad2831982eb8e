# The WebAssembly geometry decoder (formats/wasm/mepack_decoder_wasm.cpp) for the browser plugin:
# build/wasm/mepack_decoder.wasm, compiled from the same C++ sources as the native decoder by
# clang --target=wasm32-wasi with Debian's wasi-libc and libc++ for wasm32 (setup.sh installs
# them: lld-14 wasi-libc libc++-14-dev-wasm32 libc++abi-14-dev-wasm32 libclang-rt-14-dev-wasm32).
# Optional: when that toolchain is not found (or MEPACK_WASM is OFF) the target is absent and the
# plugin keeps its pure-JS decoder. Nothing is fetched.
option(MEPACK_WASM "Build the WebAssembly decoder when clang can target wasm32-wasi" ON)
set(MEPACK_WASM_DECODER "")
if(NOT MEPACK_WASM)
  return()
endif()
find_program(MEPACK_WASM_CLANG NAMES clang++-14 clang++)
find_path(MEPACK_MESHOPT_INCLUDE_DIR meshoptimizer.h)
if(NOT MEPACK_WASM_CLANG OR NOT MEPACK_MESHOPT_INCLUDE_DIR)
  message(STATUS "WebAssembly decoder: off (no clang++)")
  return()
endif()
set(MEPACK_WASM_DIR ${CMAKE_BINARY_DIR}/wasm)
file(MAKE_DIRECTORY ${MEPACK_WASM_DIR}/include ${MEPACK_WASM_DIR}/obj)
# The decode path includes meshoptimizer.h (the encoder's reordering, dropped at link time):
# only that header, not /usr/include, goes on the wasm include path.
configure_file(${MEPACK_MESHOPT_INCLUDE_DIR}/meshoptimizer.h ${MEPACK_WASM_DIR}/include/meshoptimizer.h COPYONLY)
set(MEPACK_WASM_FLAGS --target=wasm32-wasi -std=c++17 -O3 -DNDEBUG -fno-exceptions -mbulk-memory
    -mnontrapping-fptoint -msign-ext -I${CMAKE_SOURCE_DIR} -I${MEPACK_WASM_DIR}/include)
# A WASI "reactor" (a library: _initialize constructs the globals, no main), the stack first (an overflow traps instead of overwriting
# data), and the memory capped at 2 GiB.
set(MEPACK_WASM_LINK_FLAGS -mexec-model=reactor -Wl,--stack-first -Wl,-z,stack-size=1048576
    -Wl,--max-memory=2147483648 -Wl,--strip-all -Wl,--gc-sections)
# Configure-time probe: compile and link a C++ file with libc++ (absent packages fail here).
file(WRITE ${MEPACK_WASM_DIR}/probe.cpp
     "#include <vector>\nextern \"C\" __attribute__((export_name(\"f\"))) int f(int n) { std::vector<int> v(n); return int(v.size()); }\n")
execute_process(COMMAND ${MEPACK_WASM_CLANG} ${MEPACK_WASM_FLAGS} ${MEPACK_WASM_LINK_FLAGS} ${MEPACK_WASM_DIR}/probe.cpp
                        -o ${MEPACK_WASM_DIR}/probe.wasm
                RESULT_VARIABLE probe_result OUTPUT_QUIET ERROR_VARIABLE probe_error)
if(NOT probe_result EQUAL 0)
  message(STATUS "WebAssembly decoder: off (clang cannot build for wasm32-wasi: ${probe_error})")
  return()
endif()
message(STATUS "WebAssembly decoder: ${MEPACK_WASM_DIR}/mepack_decoder.wasm")

set(MEPACK_WASM_SOURCES
  formats/wasm/mepack_decoder_wasm.cpp
  formats/lzma_decoder.cpp
  formats/normal_codec.cpp
  formats/mesh_stream_codec.cpp
  formats/mesh_stream_codec_connectivity.cpp
  formats/mesh_stream_codec_entropy.cpp
  formats/mesh_stream_codec_normals.cpp
  formats/mesh_stream_codec_positions.cpp
  formats/mesh_stream_codec_decimal.cpp
  formats/mesh_stream_codec_clustered_normals.cpp
  pipeline/model.cpp
  pipeline/mesh_geometry.cpp
  pipeline/regenerate_normals.cpp
  pipeline/normals_component_type.cpp
  pipeline/normals_crease.cpp
  pipeline/normals_directions.cpp
  pipeline/normals_kmeans.cpp
  pipeline/normals_onepass.cpp
  pipeline/weld.cpp
)
set(objects "")
foreach(source ${MEPACK_WASM_SOURCES})
  string(REPLACE "/" "_" name ${source})
  set(object ${MEPACK_WASM_DIR}/obj/${name}.o)
  add_custom_command(OUTPUT ${object}
    COMMAND ${MEPACK_WASM_CLANG} ${MEPACK_WASM_FLAGS} -MD -MF ${object}.d -c ${CMAKE_SOURCE_DIR}/${source} -o ${object}
    DEPENDS ${CMAKE_SOURCE_DIR}/${source}
    DEPFILE ${object}.d
    COMMENT "wasm32: ${source}" VERBATIM)
  list(APPEND objects ${object})
endforeach()
add_custom_command(OUTPUT ${MEPACK_WASM_DIR}/mepack_decoder.wasm
  COMMAND ${MEPACK_WASM_CLANG} ${MEPACK_WASM_FLAGS} ${MEPACK_WASM_LINK_FLAGS} ${objects} -o ${MEPACK_WASM_DIR}/mepack_decoder.wasm
  DEPENDS ${objects}
  COMMENT "wasm32: mepack_decoder.wasm" VERBATIM)
add_custom_target(mepack_decoder_wasm ALL DEPENDS ${MEPACK_WASM_DIR}/mepack_decoder.wasm)
set(MEPACK_WASM_DECODER ${MEPACK_WASM_DIR}/mepack_decoder.wasm)
