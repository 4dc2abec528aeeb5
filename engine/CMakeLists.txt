# One simulation, case in -> result out. No threads, no database.
file(GLOB VDVP_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_engine ${VDVP_ENGINE_SOURCES})
target_include_directories(vdvp_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_engine PUBLIC vdvp_solvers)
add_subdirectory(io)

# The 8.17-8.19 specs: the shipped spec file is their one copy, embedded as a raw string literal
# (engine/surrogate.cpp plant_surrogate_specs). CMake re-runs when the file changes.
set(VDVP_PLANT_SPEC_FILE ${PROJECT_SOURCE_DIR}/studies/doe/surrogate-spec.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${VDVP_PLANT_SPEC_FILE})
file(READ ${VDVP_PLANT_SPEC_FILE} VDVP_PLANT_SPEC_TEXT)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/engine/plant_surrogate_spec.inc.tmp
     "R\"vdvpspec(${VDVP_PLANT_SPEC_TEXT})vdvpspec\"\n")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/generated/engine/plant_surrogate_spec.inc.tmp
     ${CMAKE_CURRENT_BINARY_DIR}/generated/engine/plant_surrogate_spec.inc ONLY_IF_DIFFERENT)
target_include_directories(vdvp_engine PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
