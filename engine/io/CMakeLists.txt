# Files into the engine's typed structs (pump, case, area CSV); the engine core reads no files.
file(GLOB VDVP_ENGINE_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_engine_io ${VDVP_ENGINE_IO_SOURCES})
target_include_directories(vdvp_engine_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_engine_io PUBLIC vdvp_engine vdvp_common nlohmann_json::nlohmann_json)
