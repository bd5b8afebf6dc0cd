# C++ benchmarks: bench/<module>/*.cpp -> bench_<module>_<file> executables in
# <build>/bench, each a standalone program that prints its own table (the
# Python scripts beside them run these and the reference libraries together).
foreach(module IN LISTS LIBGEOM_MODULES)
  file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  foreach(src IN LISTS _benches)
    get_filename_component(name ${src} NAME_WE)
    set(target bench_${module}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE libgeom::geom TBB::tbb OpenMeshCore OpenSubdiv::osdCPU)
    target_compile_options(${target} PRIVATE -O3)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  endforeach()
endforeach()
