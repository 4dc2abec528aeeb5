# One simulation, case in -> result out. No threads, no database.
file(GLOB VDVP_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_engine ${VDVP_ENGINE_SOURCES})
target_include_directories(vdvp_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_engine PUBLIC vdvp_solvers)
add_subdirectory(io)
