cmake_minimum_required(VERSION 3.25)
project(libgeom VERSION 0.1.0 DESCRIPTION "Geometric modeling kernel" LANGUAGES CXX)

# The modules of the library, in layer order (each depends only on earlier
# ones). Adding a module: create libgeom/include/geom/<name>/, libgeom/src/<name>/
# and tests/cpp/<name>/, and add <name> here.
set(LIBGEOM_ALL_MODULES core mesh curve surface subdiv implicit tessellate scene render procedural)

set(LIBGEOM_MODULES "${LIBGEOM_ALL_MODULES}" CACHE STRING
    "Modules to build (a prefix of the layer order is always consistent)")
option(LIBGEOM_BUILD_TESTS "Build the C++ tests and register them with ctest" ON)
option(LIBGEOM_BUILD_CLI "Build the geom command-line tool" ON)
option(LIBGEOM_BUILD_PYTHON "Build the Python extension libgeom._core" OFF)
option(LIBGEOM_BUILD_BENCH "Build the C++ benchmarks in bench/" OFF)
option(LIBGEOM_SANITIZE "Build everything with AddressSanitizer + UBSan" OFF)
option(LIBGEOM_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(BUILD_SHARED_LIBS "Build libgeom as a shared library" ON)
option(LIBGEOM_USE_CCACHE "Use ccache when it is installed" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Libraries of the build tree are found from executables and the Python module.
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

if(LIBGEOM_USE_CCACHE)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LibgeomFlags)
include(LibgeomDependencies)

add_subdirectory(libgeom)
if(LIBGEOM_BUILD_CLI)
  add_subdirectory(bindings/cli)
endif()
if(LIBGEOM_BUILD_PYTHON)
  add_subdirectory(bindings/python)
endif()
if(LIBGEOM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LIBGEOM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(LIBGEOM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
