cmake_minimum_required(VERSION 3.20)
project(mepack VERSION 0.1.0 LANGUAGES CXX)

# mepack: building-services (MEP) models made small for storage, transmission and display.
# One library (pipeline stages, format readers/writers, codecs, generator), the `mepack`
# command-line tool, and one GoogleTest suite run through CTest.

option(MEPACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MEPACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(MEPACK_MODELS_DIR "${CMAKE_SOURCE_DIR}/../shared/models" CACHE PATH
    "Real IFC/glTF models used by tests and benchmarks (overridden at run time by MEPACK_MODELS)")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_program(MEPACK_CCACHE ccache)
if(MEPACK_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MEPACK_CCACHE})
endif()
if(MEPACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(LibLZMA REQUIRED)  # MEPACK_mesh_compression lzma blocks (formats/lzma_stream.h)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)

# IFC++ (Debian libifcplusplus-dev) ships no CMake config and keeps its libraries outside the
# linker's default path, so find it by hand and give our binaries an RPATH to it. Its geometry
# part (Carve) is header-only and sets CARVE_SYSTEM_BOOST / CARVE_USE_EXACT_PREDICATES itself;
# it needs only Boost's headers. Only formats/ifc_*.cpp include these headers.
find_path(MEPACK_IFCPP_INCLUDE_DIR ifcpp/model/BuildingModel.h REQUIRED)
find_path(MEPACK_CARVE_INCLUDE_DIR carve/carve.hpp REQUIRED)
find_path(MEPACK_BOOST_INCLUDE_DIR boost/shared_ptr.hpp REQUIRED)
find_library(MEPACK_IFCPP_LIBRARY IfcPlusPlus HINTS /usr/lib/ifcplusplus PATH_SUFFIXES ifcplusplus REQUIRED)
find_library(MEPACK_CARVE_LIBRARY carve HINTS /usr/lib/ifcplusplus PATH_SUFFIXES ifcplusplus REQUIRED)
add_library(mepack_ifcpp INTERFACE)
target_include_directories(mepack_ifcpp SYSTEM INTERFACE
  ${MEPACK_IFCPP_INCLUDE_DIR} ${MEPACK_CARVE_INCLUDE_DIR} ${MEPACK_BOOST_INCLUDE_DIR})
target_link_libraries(mepack_ifcpp INTERFACE ${MEPACK_IFCPP_LIBRARY} ${MEPACK_CARVE_LIBRARY})
get_filename_component(MEPACK_IFCPP_LIBRARY_DIR ${MEPACK_IFCPP_LIBRARY} DIRECTORY)
list(APPEND CMAKE_BUILD_RPATH ${MEPACK_IFCPP_LIBRARY_DIR})
list(APPEND CMAKE_INSTALL_RPATH ${MEPACK_IFCPP_LIBRARY_DIR})

# Sources, by layer. Each area keeps its own list.
set(MEPACK_PIPELINE_SOURCES
  pipeline/model.cpp
  pipeline/check_model.cpp
  pipeline/mesh_geometry.cpp
  pipeline/error_budget.cpp
  pipeline/error_budget_levels.cpp
  pipeline/pipeline.cpp
  pipeline/weld.cpp
  pipeline/surface_division.cpp
  pipeline/vertex_classification.cpp
  pipeline/volume_quadric.cpp
  pipeline/edge_collapse.cpp
  pipeline/simplify_paper.cpp
  pipeline/simplify_classic.cpp
  pipeline/simplify_similarity.cpp
  pipeline/simplify_meshopt.cpp
  pipeline/simplify.cpp
  pipeline/regenerate_normals.cpp
  pipeline/normals_component_type.cpp
  pipeline/normals_directions.cpp
  pipeline/normals_kmeans.cpp
  pipeline/normals_onepass.cpp
  pipeline/normals_crease.cpp
  pipeline/kdtree.cpp
  pipeline/similarity.cpp
  pipeline/rigid_alignment.cpp
  pipeline/shape_signature.cpp
  pipeline/instance.cpp
  pipeline/instance_breakdown.cpp
  pipeline/instance_geometry.cpp
  pipeline/instance_parts.cpp
  pipeline/instance_stretch.cpp
)
set(MEPACK_FORMATS_SOURCES
  formats/ifc_chunk.cpp
  formats/ifc_reader.cpp
  formats/step_scanner.cpp
  formats/ifc_writer.cpp
  formats/tinygltf_impl.cpp
  formats/gltf_metadata.cpp
  formats/gltf_extras_split.cpp
  formats/gltf_reader.cpp
  formats/gltf_writer.cpp
  formats/model_io.cpp
  formats/obj_reader.cpp
  formats/normal_codec.cpp
  formats/zlib_stream.cpp
  formats/mesh_stream_codec.cpp
  formats/mesh_stream_codec_connectivity.cpp
  formats/mesh_stream_codec_entropy.cpp
  formats/lzma_stream.cpp
  formats/lzma_decoder.cpp
  formats/mesh_stream_codec_normals.cpp
  formats/mesh_stream_codec_positions.cpp
  formats/mesh_stream_codec_decimal.cpp
  formats/mesh_block_layout.cpp
  formats/mesh_stream_codec_clustered_normals.cpp
  formats/output_encoding_meshopt.cpp
  formats/property_dictionary.cpp
  formats/property_dictionary_columns.cpp
  formats/gltf_document.cpp
  formats/mepack_extension.cpp
  formats/mepack_extension_nodes.cpp
  formats/mepack_extension_meshes.cpp
  formats/gltf_decode.cpp
  formats/draco_compression.cpp
  formats/output_encoding.cpp
  ${CMAKE_BINARY_DIR}/generated/property_dictionary_data.cpp
  formats/gltf_gpu_instancing.cpp
)
set(MEPACK_ASSETS_SOURCES
  assets/generator/shapes.cpp
  assets/generator/mep_generator.cpp
)
set(MEPACK_COMPARE_SOURCES
  compare/surface_distance.cpp
  compare/io_util.cpp
  compare/gltf_asset.cpp
  compare/gltf_rewrite.cpp
  compare/gltf_decode.cpp
  compare/surface_metrics.cpp
  compare/contender_raw.cpp
  compare/contender_draco.cpp
  compare/contender_meshopt.cpp
  compare/contender_gltfpack.cpp
  compare/contender_gltf_transform.cpp
  compare/contender_mepack.cpp
  compare/harness.cpp
  compare/report_writer.cpp
)

# The property dictionary of MEPACK_properties, compiled in (formats/property_dictionary.h).
set(MEPACK_DICTIONARY_FILE ${CMAKE_SOURCE_DIR}/assets/dictionary/mepack-properties-v2.txt)
file(READ ${MEPACK_DICTIONARY_FILE} MEPACK_DICTIONARY_TEXT)
configure_file(formats/property_dictionary_data.cpp.in ${CMAKE_BINARY_DIR}/generated/property_dictionary_data.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MEPACK_DICTIONARY_FILE})

add_library(mepack_lib STATIC
  ${MEPACK_PIPELINE_SOURCES} ${MEPACK_FORMATS_SOURCES} ${MEPACK_ASSETS_SOURCES} ${MEPACK_COMPARE_SOURCES})
target_include_directories(mepack_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(mepack_lib PRIVATE -Wall -Wextra)
# Debian's tiny_gltf.h includes <stb_image.h>; textures are not our concern, so leave stb out.
target_compile_definitions(mepack_lib PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_USE_CPP14 TINYGLTF_NO_INCLUDE_JSON)
target_link_libraries(mepack_lib PUBLIC Threads::Threads ZLIB::ZLIB LibLZMA::LibLZMA Eigen3::Eigen nlohmann_json::nlohmann_json
  draco::draco meshoptimizer::meshoptimizer)
# IFC++ headers stay private to formats/ifc_*.cpp; the libraries still reach every executable.
target_link_libraries(mepack_lib PRIVATE mepack_ifcpp)
# Zopfli (Debian libzopfli-dev): an optimal-parse deflate encoder for the property stream; its
# output is ordinary zlib data, so no decoder changes (formats/property_dictionary.cpp).
find_library(MEPACK_ZOPFLI_LIBRARY zopfli REQUIRED)
find_path(MEPACK_ZOPFLI_INCLUDE zopfli/zopfli.h REQUIRED)
target_include_directories(mepack_lib PRIVATE ${MEPACK_ZOPFLI_INCLUDE})
target_link_libraries(mepack_lib PRIVATE ${MEPACK_ZOPFLI_LIBRARY})

# The command-line tool.
set(MEPACK_CLI_SOURCES
  cli/mepack.cpp
  cli/stable_addresses.cpp
  cli/decode_command.cpp
  cli/cli_args.cpp
  cli/commands.cpp
  cli/progress.cpp
  cli/convert_command.cpp
  cli/inspect_command.cpp
  cli/compare_command.cpp
  cli/optimize_command.cpp
  cli/generate_command.cpp
)
add_executable(mepack ${MEPACK_CLI_SOURCES})
target_compile_options(mepack PRIVATE -Wall -Wextra)
# `mepack --version` prints the project version (only the CLI's main file needs it).
set_source_files_properties(cli/mepack.cpp PROPERTIES COMPILE_DEFINITIONS MEPACK_VERSION="${PROJECT_VERSION}")
target_link_libraries(mepack PRIVATE mepack_lib)

# tcmalloc (Debian libtcmalloc-minimal4) for the CLI and the IFC benchmark: IFC++ builds millions
# of small objects per chunk and spends ~45 % of the import in glibc malloc/free; with tcmalloc the
# 0.1x station's import takes 6.2 instead of 10.1 s CPU, same model (docs/ifc-import.md). Optional
# (absent: glibc malloc), and off with the sanitizers, which bring their own allocator.
option(MEPACK_TCMALLOC "Link the mepack CLI with tcmalloc_minimal when it is installed" ON)
if(MEPACK_TCMALLOC AND NOT MEPACK_SANITIZE AND NOT MEPACK_FUZZ)
  find_library(MEPACK_TCMALLOC_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
endif()
function(mepack_use_tcmalloc target)
  if(MEPACK_TCMALLOC_LIBRARY)
    target_link_libraries(${target} PRIVATE -Wl,--no-as-needed ${MEPACK_TCMALLOC_LIBRARY})
  endif()
endfunction()
mepack_use_tcmalloc(mepack)

# Benchmarks (compare/): executables that print measured numbers and the command that made them.
add_executable(bench_normals compare/bench_normals.cpp)
target_compile_options(bench_normals PRIVATE -Wall -Wextra)
target_link_libraries(bench_normals PRIVATE mepack_lib)
add_executable(bench_ifc_import compare/bench_ifc_import.cpp)
target_compile_options(bench_ifc_import PRIVATE -Wall -Wextra)
target_compile_definitions(bench_ifc_import PRIVATE MEPACK_DEFAULT_MODELS_DIR="${MEPACK_MODELS_DIR}")
target_link_libraries(bench_ifc_import PRIVATE mepack_lib)
mepack_use_tcmalloc(bench_ifc_import)
add_executable(bench_instance compare/bench_instance.cpp)
target_compile_options(bench_instance PRIVATE -Wall -Wextra)
target_link_libraries(bench_instance PRIVATE mepack_lib)
# Error budget (issue 5): build/bench_error_budget [--setting ...] inputs... (docs/error-budget.md).
add_executable(bench_error_budget compare/bench_error_budget.cpp)
target_compile_options(bench_error_budget PRIVATE -Wall -Wextra)
target_link_libraries(bench_error_budget PRIVATE mepack_lib)
add_executable(bench_generate compare/bench_generate.cpp)
target_compile_options(bench_generate PRIVATE -Wall -Wextra)
target_link_libraries(bench_generate PRIVATE mepack_lib)

# The WebAssembly decoder for the browser plugin (optional; sets MEPACK_WASM_DECODER).
include(formats/wasm/wasm_decoder.cmake)

if(MEPACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  set(MEPACK_TEST_SOURCES
    tests/ifc_test.cpp
    tests/browser_default_output_test.cpp
    tests/ifc_chunk_test.cpp
    tests/model_test.cpp
    tests/gltf_io_test.cpp
    tests/pipeline_test.cpp
    tests/obj_reader_test.cpp
    tests/malformed_input_test.cpp
    tests/cli_test.cpp
    tests/normal_codec_test.cpp
    tests/mesh_stream_codec_test.cpp
    tests/mesh_stream_clustered_normals_test.cpp
    tests/mesh_stream_codec_connectivity_test.cpp
    tests/mesh_stream_codec_positions_test.cpp
    tests/mesh_stream_codec_decimal_test.cpp
    tests/mesh_block_layout_test.cpp
    tests/lzma_stream_test.cpp
    tests/lzma_decoder_test.cpp
    tests/wasm_decoder_test.cpp
    tests/property_dictionary_test.cpp
    tests/mepack_extension_test.cpp
    tests/shapes_test.cpp
    tests/generator_test.cpp
    tests/weld_test.cpp
    tests/surface_distance_test.cpp
    tests/simplify_test.cpp
    tests/simplify_meshopt_test.cpp
    tests/normals_test.cpp
    tests/similarity_test.cpp
    tests/instance_test.cpp
    tests/instance_stretch_test.cpp
    tests/instance_parts_test.cpp
    tests/geometry_sharing_test.cpp
    tests/compare_test.cpp
    tests/determinism_test.cpp
    tests/bad_input_corpus_test.cpp
    tests/fuzz_regression_test.cpp
    tests/batch_optimize_test.cpp
    tests/gltf_extras_split_test.cpp
    tests/error_budget_test.cpp
  )
  add_executable(mepack_tests ${MEPACK_TEST_SOURCES})
  target_compile_options(mepack_tests PRIVATE -Wall -Wextra)
  target_compile_definitions(mepack_tests PRIVATE
    MEPACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    MEPACK_DEFAULT_MODELS_DIR="${MEPACK_MODELS_DIR}"
    MEPACK_CLI_PATH="$<TARGET_FILE:mepack>")
  target_link_libraries(mepack_tests PRIVATE mepack_lib GTest::gtest GTest::gtest_main)
  add_dependencies(mepack_tests mepack)
  if(MEPACK_WASM_DECODER)  # tests/wasm_decoder_test.cpp (skips when the decoder is not built)
    target_compile_definitions(mepack_tests PRIVATE MEPACK_WASM_DECODER_PATH="${MEPACK_WASM_DECODER}")
    add_dependencies(mepack_tests mepack_decoder_wasm)
  endif()
  include(GoogleTest)
  # Cross-check of the IFC import against web-ifc (compare/webifc_crosscheck.mjs): products with
  # geometry within 10 %, triangles within 25 %, for every IFC file in ../shared/models (skips when absent).
  find_program(MEPACK_NODE node)
  if(MEPACK_NODE)
    add_test(NAME ifc_webifc_crosscheck COMMAND ${MEPACK_NODE} ${CMAKE_SOURCE_DIR}/compare/webifc_crosscheck.mjs
      --check --mepack $<TARGET_FILE:mepack> --json ${CMAKE_BINARY_DIR}/webifc_crosscheck.json)
    set_tests_properties(ifc_webifc_crosscheck PROPERTIES TIMEOUT 300)
  endif()
  gtest_discover_tests(mepack_tests DISCOVERY_TIMEOUT 300 PROPERTIES TIMEOUT 300)

  # Browser render test (viewer/ in headless Chromium): original vs optimized renders of real
  # models; PNGs land in the build tree. Exit code 77 = skipped (no models, no chromium).
  find_program(MEPACK_NODE node)
  if(MEPACK_NODE)
    add_test(NAME BrowserRender.OptimizedModelsRenderLikeTheOriginals
             COMMAND ${MEPACK_NODE} ${CMAKE_SOURCE_DIR}/tests/browser/render_test.mjs
                     --mepack $<TARGET_FILE:mepack> --models ${MEPACK_MODELS_DIR} --out ${CMAKE_BINARY_DIR}/browser)
    set_tests_properties(BrowserRender.OptimizedModelsRenderLikeTheOriginals PROPERTIES
                         SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
  endif()
endif()

add_executable(bench_simplify compare/bench_simplify.cpp)
target_compile_options(bench_simplify PRIVATE -Wall -Wextra)
target_compile_definitions(bench_simplify PRIVATE MEPACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}" MEPACK_DEFAULT_MODELS_DIR="${MEPACK_MODELS_DIR}")
target_link_libraries(bench_simplify PRIVATE mepack_lib)

# Codec benchmark (issue 6): build/bench_codecs [models...] prints the tables of docs/codecs.md.
add_executable(bench_codecs compare/bench_codecs.cpp)
target_compile_options(bench_codecs PRIVATE -Wall -Wextra)
target_compile_definitions(bench_codecs PRIVATE MEPACK_DEFAULT_MODELS_DIR="${MEPACK_MODELS_DIR}")
target_link_libraries(bench_codecs PRIVATE mepack_lib)
# Decode-speed benchmark (issue 6): build/bench_decode --dir DIR (after compare/peer_check.sh).
add_executable(bench_decode compare/bench_decode.cpp)
target_compile_options(bench_decode PRIVATE -Wall -Wextra)
target_link_libraries(bench_decode PRIVATE mepack_lib)
# Property stream benchmark (issue 6): build/bench_properties [models...] prints the property
# tables of docs/codecs.md (bytes per stream version and grouping, decode times).
add_executable(bench_properties compare/bench_properties.cpp)
target_compile_options(bench_properties PRIVATE -Wall -Wextra)
target_compile_definitions(bench_properties PRIVATE MEPACK_DEFAULT_MODELS_DIR="${MEPACK_MODELS_DIR}")
target_link_libraries(bench_properties PRIVATE mepack_lib)

# Fuzz targets of the decoders (issue 6, docs/codecs.md "Fuzzing") and of the glTF/GLB, OBJ and IFC
# readers (issue 9, docs/hardening.md). With clang:
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DMEPACK_FUZZ=ON && cmake --build build-fuzz
# builds libFuzzer binaries fuzz_<target>; with any compiler, fuzz_<target>_standalone use
# tests/fuzz/standalone_driver.cpp (random mutation for -seconds=N).
option(MEPACK_FUZZ "Build the decoder fuzz targets" OFF)
if(MEPACK_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Coverage instrumentation and sanitizers in the library the targets call.
    target_compile_options(mepack_lib PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
    target_link_options(mepack_lib INTERFACE -fsanitize=address,undefined)
  endif()
  add_executable(fuzz_make_seeds tests/fuzz/make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE mepack_lib)
  foreach(target mesh_stream property_stream gltf_decode lzma_decoder gltf_reader obj_reader ifc_reader)
    add_executable(fuzz_${target}_standalone tests/fuzz/fuzz_${target}.cpp tests/fuzz/standalone_driver.cpp)
    target_link_libraries(fuzz_${target}_standalone PRIVATE mepack_lib)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      add_executable(fuzz_${target} tests/fuzz/fuzz_${target}.cpp)
      target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
      target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
      target_link_libraries(fuzz_${target} PRIVATE mepack_lib)
    endif()
  endforeach()
endif()
