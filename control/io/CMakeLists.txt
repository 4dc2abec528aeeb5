# Files (system JSON, valve sets, schedules, duty cycles) into control's typed structs.
file(GLOB VDVP_CONTROL_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_control_io ${VDVP_CONTROL_IO_SOURCES})
target_include_directories(vdvp_control_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_control_io PUBLIC vdvp_control vdvp_engine_io vdvp_common
                      nlohmann_json::nlohmann_json)
