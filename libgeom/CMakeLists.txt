# The library target libgeom::geom: one library built from the enabled modules.
include(GNUInstallDirs)
set(_sources "")
foreach(module IN LISTS LIBGEOM_MODULES)
  if(NOT module IN_LIST LIBGEOM_ALL_MODULES)
    message(FATAL_ERROR "LIBGEOM_MODULES: unknown module '${module}'")
  endif()
  file(GLOB _module_sources CONFIGURE_DEPENDS
       "${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp")
  list(APPEND _sources ${_module_sources})
endforeach()

add_library(geom ${_sources})
add_library(libgeom::geom ALIAS geom)
set_target_properties(geom PROPERTIES
  OUTPUT_NAME geom
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME geom)
target_include_directories(geom
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(geom PUBLIC cxx_std_20)
target_compile_definitions(geom PRIVATE
  LIBGEOM_VERSION_STRING="${PROJECT_VERSION}")
# GLM is the vocabulary of the public headers; everything else stays private.
target_link_libraries(geom
  PUBLIC glm::glm
  PRIVATE TBB::tbb fmt::fmt nlohmann_json::nlohmann_json
          OpenMeshCore OpenMeshTools CGAL::CGAL OpenSubdiv::osdCPU
          lib3mf::lib3mf)
target_include_directories(geom SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR})
libgeom_use_flags(geom)
# The implicit block evaluator runs in the default rounding mode and never
# reads errno; with CGAL's -frounding-math and the default -fmath-errno GCC
# keeps its sqrt loops scalar, and at -O2 (RelWithDebInfo) its cost model
# vectorizes none of the kernel's loops (3-4x slower batch evaluation).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND "implicit" IN_LIST LIBGEOM_MODULES)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/implicit/eval.cpp PROPERTIES
    COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-rounding-math")
endif()
# The adaptive tessellation's mesh passes use no CGAL number types either
# (CGAL runs in its own translation units): -O3 and the default rounding
# mode there too, so RelWithDebInfo builds time them as Release ones do.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND "tessellate" IN_LIST LIBGEOM_MODULES)
  set_source_files_properties(
    ${CMAKE_CURRENT_SOURCE_DIR}/src/tessellate/flatten.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/tessellate/planar.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/tessellate/coarsen.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/tessellate/gaps.cpp
    PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-rounding-math")
endif()
foreach(module IN LISTS LIBGEOM_MODULES)
  target_compile_definitions(geom PUBLIC LIBGEOM_HAS_${module})
endforeach()

include(CMakePackageConfigHelpers)
install(TARGETS geom EXPORT libgeomTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(module IN LISTS LIBGEOM_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include/geom/${module})
    install(DIRECTORY include/geom/${module}
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/geom)
  endif()
endforeach()
install(EXPORT libgeomTargets NAMESPACE libgeom::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libgeom)
configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/libgeomConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/libgeomConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libgeom)
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/libgeomConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/libgeomConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/libgeomConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libgeom)
