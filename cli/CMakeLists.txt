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

# vdvp report / plot run python/vdvp_report (matplotlib) from the source tree in the build tree
# and from <prefix>/share/vdvp/python once installed (cli/run_python.cpp picks whichever exists).
target_compile_definitions(vdvp PRIVATE VDVP_PYTHON_SOURCE_DIR="${PROJECT_SOURCE_DIR}/python"
                                        VDVP_STUDIES_SOURCE_DIR="${PROJECT_SOURCE_DIR}/studies")
include(GNUInstallDirs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/vdvp_report
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vdvp/python
        PATTERN "__pycache__" EXCLUDE)
# The shipped inputs the report runs (control systems, cycles, pumps), without the C++ sources.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/studies/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vdvp/studies
        FILES_MATCHING PATTERN "*.json" PATTERN "*.csv" PATTERN "*.md")
