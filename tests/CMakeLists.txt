find_package(Catch2 2 CONFIG REQUIRED)
include(Catch)

# Shared test helpers (tests/cpp/support): random points, linspace, checks.
add_library(geom_test_support INTERFACE)
target_include_directories(geom_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_compile_definitions(geom_test_support INTERFACE
  LIBGEOM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LIBGEOM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

# One test executable per module: tests/cpp/<module>/*.cpp -> test_<module>.
foreach(module IN LISTS LIBGEOM_MODULES)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/${module}/*.cpp)
  if(NOT _tests)
    continue()
  endif()
  add_executable(test_${module} ${_tests})
  target_link_libraries(test_${module} PRIVATE libgeom::geom geom_test_support
                        Catch2::Catch2WithMain)
  libgeom_use_flags(test_${module})
  if(module STREQUAL "mesh")
    # geom/mesh/openmesh.hpp exposes OpenMesh types: its users link OpenMesh.
    # test_check_reference.cpp compares check_mesh with CGAL's PMP.
    target_link_libraries(test_${module} PRIVATE OpenMeshCore CGAL::CGAL)
  endif()
  catch_discover_tests(test_${module} TEST_PREFIX "${module}: "
                       PROPERTIES LABELS ${module})
endforeach()

# The installed package works for a consumer: install into a scratch prefix,
# then configure, build and run tests/consumer against it.
if(BUILD_SHARED_LIBS AND NOT LIBGEOM_SANITIZE)
  add_test(NAME "consumer: builds against the installed package"
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${PROJECT_BINARY_DIR}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  set_tests_properties("consumer: builds against the installed package"
    PROPERTIES LABELS consumer TIMEOUT 600)
endif()
