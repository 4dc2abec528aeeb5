# One test executable per library folder; one test file per source file inside it.
function(vdvp_add_test_dir dir lib)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  if(srcs)
    add_executable(test_${dir} ${srcs})
    target_link_libraries(test_${dir} PRIVATE ${lib} GTest::gtest_main)
    # Fixtures shared by several test files (tests/support/*.hpp).
    target_include_directories(test_${dir} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_compile_definitions(test_${dir} PRIVATE VDVP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               VDVP_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(test_${dir} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()
vdvp_add_test_dir(common vdvp_common)
vdvp_add_test_dir(solvers vdvp_solvers)
vdvp_add_test_dir(engine vdvp_engine_io)
vdvp_add_test_dir(fits vdvp_fits)
vdvp_add_test_dir(control vdvp_control_io)
vdvp_add_test_dir(results vdvp_results)
vdvp_add_test_dir(studies vdvp_studies)
vdvp_add_test_dir(cli vdvp_studies)

# The layering of DESIGN.md, checked on the sources.
add_test(NAME IncludeDirection COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-includes.sh)
# No physics equation written twice: the spring law and the stator moment live in engine/.
add_test(NAME PhysicsWrittenOnce COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-physics-once.sh)
