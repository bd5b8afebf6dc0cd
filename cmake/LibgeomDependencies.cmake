# Third-party packages (Debian packages, see scripts/setup.sh).
find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
# OpenMesh must be found in CONFIG mode: CGAL puts its own FindOpenMesh.cmake
# on CMAKE_MODULE_PATH, which fails on Debian.
find_package(OpenMesh CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)

# OpenSubdiv's CMake package refers to a static library that Debian does not
# ship; define the imported target from the header and the shared library.
find_path(OPENSUBDIV_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
find_library(OPENSUBDIV_CPU_LIBRARY NAMES osdCPU REQUIRED)
if(NOT TARGET OpenSubdiv::osdCPU)
  add_library(OpenSubdiv::osdCPU SHARED IMPORTED)
  set_target_properties(OpenSubdiv::osdCPU PROPERTIES
    IMPORTED_LOCATION "${OPENSUBDIV_CPU_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENSUBDIV_INCLUDE_DIR}")
endif()

# mesh I/O: lib3mf 1.x ships no CMake package (pkg-config lib3MF only), so
# the imported target is defined from its header and library; tinygltf is
# used header-only (its implementation is compiled in src/mesh/io_gltf.cpp).
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
find_library(LIB3MF_LIBRARY NAMES 3MF REQUIRED)
if(NOT TARGET lib3mf::lib3mf)
  add_library(lib3mf::lib3mf SHARED IMPORTED)
  set_target_properties(lib3mf::lib3mf PROPERTIES
    IMPORTED_LOCATION "${LIB3MF_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LIB3MF_INCLUDE_DIR}")
endif()
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
