# The Python module `machtex` (pybind11 + numpy) over the runtime, runtime/io and bake/eval
# (docs/python.md "Python"). Built when pybind11 and a Python interpreter that imports numpy are found;
# scripts/setup.sh installs Debian's pybind11-dev, python3-dev, python3-numpy and python3-pytest,
# so it always builds there. The module lands in ${CMAKE_CURRENT_BINARY_DIR} (PYTHONPATH=that).

option(MACHTEX_REQUIRE_PYTHON "Fail the configuration when the Python module cannot be built (scripts/setup.sh sets it)" OFF)
function(machtex_python_unavailable why)
  if(MACHTEX_REQUIRE_PYTHON)
    message(FATAL_ERROR "machtex Python module: ${why}")
  endif()
  message(STATUS "machtex Python module: skipped (${why})")
endfunction()

if(MACHTEX_FUZZ)
  message(STATUS "machtex Python module: skipped (MACHTEX_FUZZ=ON builds the fuzz targets only)")
  return()
endif()
if(MACHTEX_SANITIZE)
  # An instrumented module needs the sanitizer runtime loaded before the interpreter starts:
  # LD_PRELOAD of the compiler's libasan, and of its libstdc++ (else ASan finds no __cxa_throw to
  # intercept and aborts at the first C++ exception); CTest's python_pytest sets it
  # (tests/CMakeLists.txt).
  set(_machtex_preload "")
  foreach(_lib libasan.so libstdc++.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${_lib}
                    OUTPUT_VARIABLE _machtex_lib OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${_machtex_lib}" OR NOT EXISTS "${_machtex_lib}")
      machtex_python_unavailable("MACHTEX_SANITIZE=ON but ${CMAKE_CXX_COMPILER} names no ${_lib} to preload")
      return()
    endif()
    list(APPEND _machtex_preload "${_machtex_lib}")
  endforeach()
  list(JOIN _machtex_preload " " _machtex_preload)
  set(MACHTEX_PYTHON_PRELOAD "${_machtex_preload}" PARENT_SCOPE)
endif()

# The interpreter the module is built for and tested with: the first of python3 on PATH and
# /usr/bin/python3 that imports numpy (a pyenv or virtualenv python3 ahead on PATH often lacks
# Debian's numpy), unless MACHTEX_PYTHON names one.
set(MACHTEX_PYTHON "" CACHE FILEPATH "Python interpreter for the machtex module (empty = find one with numpy)")
set(_machtex_python "${MACHTEX_PYTHON}")
if(NOT _machtex_python)
  find_program(_machtex_path_python NAMES python3 NO_CACHE)
  foreach(_candidate IN ITEMS "${_machtex_path_python}" /usr/bin/python3)
    if(_candidate AND EXISTS "${_candidate}")
      execute_process(COMMAND "${_candidate}" -c "import numpy" RESULT_VARIABLE _numpy_missing
                      OUTPUT_QUIET ERROR_QUIET)
      if(_numpy_missing EQUAL 0)
        set(_machtex_python "${_candidate}")
        break()
      endif()
    endif()
  endforeach()
endif()
if(NOT _machtex_python)
  machtex_python_unavailable("no python3 that imports numpy; install python3-numpy")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE "${_machtex_python}")
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  machtex_python_unavailable("pybind11 not found; install pybind11-dev")
  return()
endif()
message(STATUS "machtex Python module: for ${_machtex_python} (pybind11 ${pybind11_VERSION})")

pybind11_add_module(machtex_python NO_EXTRAS  # no LTO: a faster build; the work is in the libraries
  module.cpp
  py_asset.cpp
  py_blend.cpp
  py_eval.cpp
  py_strategy.cpp
)
set_target_properties(machtex_python PROPERTIES OUTPUT_NAME machtex)
target_link_libraries(machtex_python PRIVATE machtex::eval machtex::runtime_io machtex::runtime)
target_include_directories(machtex_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(machtex_python PRIVATE MACHTEX_VERSION="${PROJECT_VERSION}"
  MACHTEX_BUILD_TOOL="$<TARGET_FILE:machtex>" MACHTEX_BUILD_PLAYER="$<TARGET_FILE:machtex-play>")
set(MACHTEX_PYTHON_EXECUTABLE "${_machtex_python}" PARENT_SCOPE)
set(MACHTEX_PYTHON_MODULE_DIR "${CMAKE_CURRENT_BINARY_DIR}" PARENT_SCOPE)

# `cmake --install`: next to machtex's libraries, where the module finds them ($ORIGIN/..).
set(MACHTEX_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages" CACHE PATH
    "Where `cmake --install` puts the machtex Python module (relative to the prefix)")
install(TARGETS machtex_python LIBRARY DESTINATION ${MACHTEX_PYTHON_INSTALL_DIR})

# The pip package (python/setup.py: `cmake --install BUILD --component python_package --prefix
# SITE`, not part of a plain install): the module at the top of site-packages, machtex's shared
# libraries in machtex.libs/ and the tools in machtex.libs/bin/, where machtex.tool_path() looks
# first. Each target's install RPATH covers both layouts.
set(_machtex_package_libs machtex.libs)
install(TARGETS machtex_python LIBRARY DESTINATION . COMPONENT python_package EXCLUDE_FROM_ALL)
set_target_properties(machtex_python PROPERTIES INSTALL_RPATH "$ORIGIN/../../;$ORIGIN/${_machtex_package_libs}")
foreach(_lib machtex_runtime machtex_runtime_io machtex_geometry machtex_atlas machtex_bake machtex_cameras
        machtex_synth machtex_eval)
  get_target_property(_type ${_lib} TYPE)
  if(_type STREQUAL "SHARED_LIBRARY")
    install(TARGETS ${_lib} LIBRARY DESTINATION ${_machtex_package_libs} COMPONENT python_package EXCLUDE_FROM_ALL)
    if(NOT _lib STREQUAL "machtex_runtime")  # the core runtime loads no machtex library
      set_target_properties(${_lib} PROPERTIES INSTALL_RPATH "${CMAKE_INSTALL_RPATH};$ORIGIN")
    endif()
  endif()
endforeach()
if(TARGET machtex_image_oiio)  # beside libmachtex_runtime_io.so, where it is looked for
  install(TARGETS machtex_image_oiio LIBRARY DESTINATION ${_machtex_package_libs} COMPONENT python_package EXCLUDE_FROM_ALL)
  set_target_properties(machtex_image_oiio PROPERTIES INSTALL_RPATH "${CMAKE_INSTALL_RPATH};$ORIGIN")
endif()
foreach(_tool machtex machtex-play)
  install(TARGETS ${_tool} RUNTIME DESTINATION ${_machtex_package_libs}/bin COMPONENT python_package EXCLUDE_FROM_ALL)
  set_target_properties(${_tool} PROPERTIES INSTALL_RPATH "${CMAKE_INSTALL_RPATH};$ORIGIN/..")
endforeach()
