# Numerics with no pump knowledge: CVODE wrapper, optimiser wrappers, least squares, LTI tools.
file(GLOB VDVP_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vdvp_library(vdvp_solvers ${VDVP_SOLVERS_SOURCES})
target_include_directories(vdvp_solvers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdvp_solvers PUBLIC vdvp_common Eigen3::Eigen SUNDIALS::cvodes SUNDIALS::nvecserial
                      SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense NLopt::nlopt PkgConfig::IPOPT)
