# The Python bindings: the package `navmap` (python/navmap) around the compiled module
# navmap._navmap (pybind11), laid out in ${PROJECT_BINARY_DIR}/python so that
# `PYTHONPATH=build/release/python python -c "import navmap"` works, and installed into a wheel by
# `pip install .` (pyproject.toml, scikit-build-core). On by default when pybind11 and Python 3's
# development files are found; the asan and fuzz presets turn it off (an ASan module cannot load
# into a plain python).

# NAVMAP_TEST_PYTHON: the interpreter of the Python tests (top-level CMakeLists.txt).

set(navmap_python_found OFF)
if(NOT DEFINED NAVMAP_BUILD_PYTHON OR NAVMAP_BUILD_PYTHON)
  # Build for the tests' interpreter unless told otherwise (pip passes its own).
  if(NOT DEFINED Python3_EXECUTABLE AND NOT SKBUILD AND EXISTS "${NAVMAP_TEST_PYTHON}")
    set(Python3_EXECUTABLE "${NAVMAP_TEST_PYTHON}")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(navmap_python_found ON)
  endif()
endif()
option(NAVMAP_BUILD_PYTHON "Build the Python bindings (pybind11)" ${navmap_python_found})
if(NOT NAVMAP_BUILD_PYTHON)
  return()
endif()
if(NOT navmap_python_found)
  message(FATAL_ERROR "NAVMAP_BUILD_PYTHON is on but pybind11 or Python 3's development files "
                      "were not found: run scripts/install-deps (python3-dev, pybind11-dev)")
endif()
message(STATUS "navmap: Python bindings for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

# A static libnavmap goes into the module, a shared object.
get_target_property(navmap_type navmap TYPE)
if(navmap_type STREQUAL "STATIC_LIBRARY")
  set_property(TARGET navmap PROPERTY POSITION_INDEPENDENT_CODE ON)
endif()

set(navmap_package_dir ${PROJECT_BINARY_DIR}/python/navmap)
pybind11_add_module(navmap_python MODULE NO_EXTRAS
  src/module.cpp
  src/arrays.cpp
  src/geometry.cpp
  src/segmentation.cpp
  src/nav_map.cpp
  src/mapping.cpp
  src/log.cpp
  src/eval.cpp
)
target_link_libraries(navmap_python PRIVATE navmap::navmap navmap_warnings)
set_target_properties(navmap_python PROPERTIES
  OUTPUT_NAME _navmap
  LIBRARY_OUTPUT_DIRECTORY ${navmap_package_dir}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# The pure-Python part of the package, copied next to the module (configure_file re-runs when
# a file changes).
set(navmap_package_files __init__.py)
foreach(f IN LISTS navmap_package_files)
  configure_file(navmap/${f} ${navmap_package_dir}/${f} COPYONLY)
endforeach()

# The wheel: the module and the rawlog reader side by side in the package, where libnavmap
# (linked into the module) looks for the reader first (src/io/child_process.cpp).
if(SKBUILD)
  install(TARGETS navmap_python LIBRARY DESTINATION navmap COMPONENT python)
  install(TARGETS navmap_rawlog_reader RUNTIME DESTINATION navmap COMPONENT python)
endif()

if(NAVMAP_BUILD_TESTS AND NAVMAP_BUILD_APPS)
  add_subdirectory(tests)
endif()
