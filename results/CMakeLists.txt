# The SQLite store: schema and migrations, writer, queries, export.
file(GLOB VDVP_RESULTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_results ${VDVP_RESULTS_SOURCES})
target_include_directories(vdvp_results PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_results PUBLIC vdvp_common SQLite::SQLite3 nlohmann_json::nlohmann_json
                                           Threads::Threads)
target_compile_definitions(vdvp_results PRIVATE
  VDVP_VERSION="${PROJECT_VERSION}" VDVP_GIT_SHA="${VDVP_GIT_SHA}" VDVP_GIT_DIRTY=${VDVP_GIT_DIRTY}
  VDVP_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
