# The floor: error types, units, the strict JSON reader, the CSV reader, the seeded generator.
file(GLOB VDVP_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_common ${VDVP_COMMON_SOURCES})
target_include_directories(vdvp_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_common PUBLIC nlohmann_json::nlohmann_json)
