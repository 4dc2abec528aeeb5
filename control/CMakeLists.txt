# The control systems of Ch. 7-9: valves, controllers, plants and duty cycles as engine
# components, and their analysis. No file formats here (control/io reads them).
file(GLOB VDVP_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_control ${VDVP_CONTROL_SOURCES})
target_include_directories(vdvp_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_control PUBLIC vdvp_engine vdvp_solvers vdvp_common)
add_subdirectory(io)
