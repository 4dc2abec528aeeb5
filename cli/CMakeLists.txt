# The vdvp command. Thin: parsing, progress, exit codes.
file(GLOB VDVP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vdvp ${VDVP_CLI_SOURCES})
target_link_libraries(vdvp PRIVATE vdvp_studies CLI11::CLI11)
