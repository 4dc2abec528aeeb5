# The vdvp command. Thin: parsing, progress, exit codes.
file(GLOB VDVP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vdvp ${VDVP_CLI_SOURCES})
target_link_libraries(vdvp PRIVATE vdvp_studies CLI11::CLI11)

# The man page and bash completion come from the registered options (cli/cmd_docs.cpp), so they
# are rewritten whenever vdvp is relinked; installed by the top-level CMakeLists.txt.
set(VDVP_MAN_PAGE ${CMAKE_CURRENT_BINARY_DIR}/vdvp.1 PARENT_SCOPE)
set(VDVP_BASH_COMPLETION ${CMAKE_CURRENT_BINARY_DIR}/vdvp.bash PARENT_SCOPE)
add_custom_command(
  TARGET vdvp POST_BUILD
  COMMAND vdvp internal-docs man --out ${CMAKE_CURRENT_BINARY_DIR}/vdvp.1
  COMMAND vdvp internal-docs bash --out ${CMAKE_CURRENT_BINARY_DIR}/vdvp.bash
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/vdvp.1 ${CMAKE_CURRENT_BINARY_DIR}/vdvp.bash
  COMMENT "vdvp: man page and bash completion from the CLI options"
  VERBATIM)
