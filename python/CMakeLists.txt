# The Python module `selfcharge` (docs/python.md): pybind11 bindings over the
# pipeline functions the CLI calls (src/module.cpp) and a pure-Python layer
# (selfcharge/*.py: keyword arguments, typed results, to_xarray()).
#
# In the build tree the package is ${CMAKE_BINARY_DIR}/python/selfcharge
# (PYTHONPATH=build/python); `cmake --install` puts it in
# PREFIX/${SELFCHARGE_PYTHON_INSTALL_DIR}/selfcharge beside PREFIX/bin/selfcharge;
# `pip install .` (pyproject.toml, setup.py) builds this target with CMake.
#
# Debian's interpreter is the default: a `python3` earlier on PATH (pyenv)
# has neither numpy nor the headers this module was built against.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(SELFCHARGE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "the interpreter the module is built for")
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(_selfcharge MODULE src/module.cpp)
target_link_libraries(_selfcharge PRIVATE selfcharge_pipeline selfcharge_sweep)
set(_pkg ${CMAKE_BINARY_DIR}/python/selfcharge)
set_target_properties(_selfcharge PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_pkg})

file(GLOB SELFCHARGE_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/selfcharge/*.py)
# The .py files are copied beside the extension (editing one refreshes the
# build tree's package).
add_custom_target(selfcharge_python_sources ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_pkg}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${SELFCHARGE_PY_SOURCES} ${_pkg}
  DEPENDS ${SELFCHARGE_PY_SOURCES})
add_dependencies(_selfcharge selfcharge_python_sources)

set(SELFCHARGE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "where `cmake --install` puts the selfcharge package, relative to the prefix")
install(TARGETS _selfcharge LIBRARY DESTINATION ${SELFCHARGE_PYTHON_INSTALL_DIR}/selfcharge)
install(FILES ${SELFCHARGE_PY_SOURCES} DESTINATION ${SELFCHARGE_PYTHON_INSTALL_DIR}/selfcharge)
