# The geom tool. Each subcommand lives in cmd_<name>.cpp and defines
# `void register_<name>(CLI::App& app, cli::Context& ctx)`; the list of
# subcommands is generated from the file names, so adding one is adding a file.
find_package(CLI11 CONFIG REQUIRED)
file(GLOB _cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(_registry "")
foreach(src IN LISTS _cmd_sources)
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" name ${name})
  string(APPEND _registry "LIBGEOM_CLI_COMMAND(${name})\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/commands.inc CONTENT "${_registry}")

file(GLOB _cli_support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support_*.cpp)
add_executable(geom_cli main.cpp ${_cmd_sources} ${_cli_support})
set_target_properties(geom_cli PROPERTIES OUTPUT_NAME geom
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(geom_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated
                                            ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(geom_cli PRIVATE libgeom::geom CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json)
libgeom_use_flags(geom_cli)
if(SKBUILD)
  install(TARGETS geom_cli DESTINATION ${SKBUILD_SCRIPTS_DIR})
else()
  install(TARGETS geom_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
