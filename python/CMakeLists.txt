# The vdvp Python module: the pure-Python package python/vdvp/ plus its extension vdvp._core
# (pybind11, src/module.cpp), assembled in <build>/python/vdvp so that
# PYTHONPATH=<build>/python makes `import vdvp` work without installing (python/README.md).

# Debian's interpreter is the one python3-numpy, python3-pandas and pybind11-dev belong to; a
# python3 found first on PATH (pyenv, a venv) may lack them. -DPython3_EXECUTABLE=... overrides.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the vdvp module")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(VDVP_PY_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/vdvp)

# NO_EXTRAS: no LTO, so the module links in seconds against the static libraries.
pybind11_add_module(vdvp_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(vdvp_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY
                                             ${VDVP_PY_PACKAGE_DIR})
target_link_libraries(vdvp_python PRIVATE vdvp_studies)

# The .py files beside the extension, copied again whenever one changes.
file(GLOB VDVP_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vdvp/*.py)
set(VDVP_PY_COPIES)
foreach(src ${VDVP_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(
    OUTPUT ${VDVP_PY_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${VDVP_PY_PACKAGE_DIR}/${name}
    DEPENDS ${src}
    VERBATIM)
  list(APPEND VDVP_PY_COPIES ${VDVP_PY_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(vdvp_python_files ALL DEPENDS ${VDVP_PY_COPIES})
add_dependencies(vdvp_python vdvp_python_files)

# `cmake --install build [--prefix P]`: the package into P/lib/python3.X/dist-packages/vdvp when
# the interpreter has that directory on sys.path (Debian: P = /usr/local), else into
# P/lib/python3.X/site-packages/vdvp (P = ~/.local: the user site). Decided at install time,
# since --prefix may differ from the configured prefix. -DVDVP_PYTHON_INSTALL_DIR=DIR (relative
# to the prefix) fixes the directory instead.
set(VDVP_PYTHON_INSTALL_DIR "" CACHE STRING
    "where `cmake --install` puts the vdvp package, relative to the prefix (empty: automatic)")
if(VDVP_PYTHON_INSTALL_DIR)
  install(TARGETS vdvp_python LIBRARY DESTINATION ${VDVP_PYTHON_INSTALL_DIR}/vdvp)
  install(FILES ${VDVP_PY_SOURCES} DESTINATION ${VDVP_PYTHON_INSTALL_DIR}/vdvp)
else()
  set(pyver python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR})
  install(CODE "
    execute_process(
      COMMAND \"${Python3_EXECUTABLE}\" -c
        \"import sys; d = sys.argv[1] + '/lib/${pyver}/'; print(d + ('dist-packages' if d + 'dist-packages' in sys.path else 'site-packages'))\"
        \"\${CMAKE_INSTALL_PREFIX}\"
      OUTPUT_VARIABLE vdvp_py_dir OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
    file(INSTALL DESTINATION \"\${vdvp_py_dir}/vdvp\" TYPE FILE
         FILES ${VDVP_PY_SOURCES} \"$<TARGET_FILE:vdvp_python>\")
  ")
endif()

# pytest as one ctest test: the package from the build tree, the vdvp binary the tests compare
# against, the shipped inputs from the source tree.
if(VDVP_BUILD_TESTS)
  add_test(NAME python_api
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(
    python_api
    PROPERTIES ENVIRONMENT
               "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};VDVP_EXE=$<TARGET_FILE:vdvp>;VDVP_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1"
               TIMEOUT 600)
endif()
