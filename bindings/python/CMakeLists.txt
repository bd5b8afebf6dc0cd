# The extension libgeom._core. Each bind_<module>.cpp (and each
# bind_<module>_<part>.cpp, for a module bound in several files) defines
# `void bind_<stem>(pybind11::module_&)` after its file name; the calls are
# generated from the file names (only for enabled modules).
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 3 CONFIG REQUIRED)

set(_bind_sources "")
set(_registry "")
foreach(module IN LISTS LIBGEOM_MODULES)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bind_${module}.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/bind_${module}_*.cpp)
  list(SORT _srcs)
  foreach(_src IN LISTS _srcs)
    get_filename_component(_stem ${_src} NAME_WE)
    string(REGEX REPLACE "^bind_" "" _stem ${_stem})
    list(APPEND _bind_sources ${_src})
    string(APPEND _registry "LIBGEOM_PY_MODULE(${_stem})\n")
  endforeach()
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/py_modules.inc CONTENT "${_registry}")

pybind11_add_module(_core MODULE module.cpp ${_bind_sources})
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated
                                         ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(_core PRIVATE libgeom::geom)
libgeom_use_flags(_core)

if(SKBUILD)
  install(TARGETS _core DESTINATION libgeom)
else()
  # In the build tree, assemble an importable package in <build>/python:
  # the pure-Python sources are linked in, _core is built beside them.
  set(_pkg ${PROJECT_BINARY_DIR}/python/libgeom)
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_pkg})
  file(GLOB _py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libgeom/*.py)
  file(MAKE_DIRECTORY ${_pkg})
  foreach(py IN LISTS _py_sources)
    get_filename_component(name ${py} NAME)
    file(CREATE_LINK ${py} ${_pkg}/${name} SYMBOLIC)
  endforeach()
  if(BUILD_SHARED_LIBS)
    set_target_properties(_core PROPERTIES BUILD_RPATH "$<TARGET_FILE_DIR:geom>")
  endif()
endif()
