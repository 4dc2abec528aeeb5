# Regression: nested polynomial surrogates, spring-rate and leakage identification, metrics.
file(GLOB VDVP_FITS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_fits ${VDVP_FITS_SOURCES})
target_include_directories(vdvp_fits PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_fits PUBLIC vdvp_solvers vdvp_engine_io vdvp_results nlohmann_json::nlohmann_json)
