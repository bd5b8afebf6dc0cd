# libFuzzer targets (LIBGEOM_FUZZ=ON, needs clang: configure with
# -DCMAKE_CXX_COMPILER=clang++). Each target is instrumented with libFuzzer
# and AddressSanitizer + UBSan; the library is built with the same flags by
# LIBGEOM_SANITIZE. Run: build/bin/fuzz_scene -max_total_time=60 tests/fuzz/corpus/scene
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LIBGEOM_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
foreach(target fuzz_scene fuzz_expression)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_link_libraries(${target} PRIVATE libgeom::geom)
  target_compile_definitions(${target} PRIVATE
    LIBGEOM_FUZZ_BASE_DIR="${PROJECT_SOURCE_DIR}/samples/scenes")
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
# The seed corpus: the sample scenes.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz/corpus/scene)
file(GLOB _seeds ${PROJECT_SOURCE_DIR}/samples/scenes/*.json)
file(COPY ${_seeds} DESTINATION ${PROJECT_BINARY_DIR}/fuzz/corpus/scene)
# Coverage feedback from inside the library, not only from the harness.
if(NOT LIBGEOM_SANITIZE)
  target_compile_options(geom PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(geom PRIVATE -fsanitize=address,undefined)
else()
  target_compile_options(geom PRIVATE -fsanitize=fuzzer-no-link)
endif()
