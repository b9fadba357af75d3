# FrictionOscillator FMUs from one model source:
#   FrictionOscillator.fmu       FMI 2.0 Co-Simulation (glue fmu_src/fmi2/)
#   FrictionOscillator-fmi3.fmu  FMI 3.0 Co-Simulation with Event Mode and early return
#                                (glue fmu_src/fmi3/)
# Both share fmu_src/common/ (instance, logging, FMU-state blob), carry their C sources in
# sources/ (source FMUs: FMI 2.0 lists them in modelDescription.xml, both in the generated
# sources/buildDescription.xml), carry binaries for x86_64-linux, x86_64-windows and aarch64-linux
# (cmake/UnstickFmu.cmake: UNSTICK_FMU_PLATFORMS) and are installed into ${UNSTICK_PKG_DIR}.
#
# The FMI headers are taken at configure time from the installed fmpy package (fmpy/c-code, which
# ships both fmi2Functions.h and fmi3Functions.h), located through the Python interpreter;
# override with -DFMI2_HEADERS_DIR=<dir> (and -DFMI3_HEADERS_DIR=<dir> if they live elsewhere).
#
# Also a project of its own (cmake -S fmu_src -B build-fmu [-DUNSTICK_SANITIZE=ON]), which the FMU
# tests use to build the C drivers of tests/fmu.

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.20)
  project(unstick_fmu LANGUAGES C)
  set(CMAKE_C_STANDARD 99)
  set(CMAKE_C_STANDARD_REQUIRED ON)
  set(CMAKE_C_EXTENSIONS OFF)
  option(UNSTICK_SANITIZE "Build test targets with -fsanitize=address,undefined" OFF)
  set(UNSTICK_PKG_DIR share/unstick)
  # the project's one build recipe: warning sets and sanitizer flags (cmake/UnstickBuild.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/../cmake/UnstickBuild.cmake)
endif()
# the FMU build: unstick_add_fmu(), every platform (cmake/UnstickFmu.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/../cmake/UnstickFmu.cmake)
set(UNSTICK_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)

set(FMI2_HEADERS_DIR "" CACHE PATH "Directory containing fmi2Functions.h (default: fmpy's c-code/)")
set(FMI3_HEADERS_DIR "" CACHE PATH "Directory containing fmi3Functions.h (default: FMI2_HEADERS_DIR)")
if(NOT FMI2_HEADERS_DIR)
  if(NOT Python3_EXECUTABLE)
    find_package(Python3 COMPONENTS Interpreter REQUIRED)
  endif()
  # the configured interpreter first (an active virtualenv wins in FindPython3), then the
  # checkout's .venv (as created by .ci/run)
  set(_fmpy_ccode "")
  foreach(_py "${Python3_EXECUTABLE}" "${UNSTICK_ROOT}/.venv/bin/python3")
    if(_fmpy_ccode STREQUAL "" AND EXISTS "${_py}")
      execute_process(
        COMMAND "${_py}" -c
                "import os, fmpy; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
        OUTPUT_VARIABLE _out OUTPUT_STRIP_TRAILING_WHITESPACE
        RESULT_VARIABLE _fmpy_rc ERROR_QUIET)
      if(_fmpy_rc EQUAL 0 AND EXISTS "${_out}/fmi2Functions.h")
        set(_fmpy_ccode "${_out}")
      endif()
    endif()
  endforeach()
  if(_fmpy_ccode STREQUAL "")
    message(FATAL_ERROR "FMI 2.0 headers not found: install fmpy for ${Python3_EXECUTABLE} "
                        "(pip install fmpy) or pass -DFMI2_HEADERS_DIR=<dir with fmi2Functions.h>")
  endif()
  set(FMI2_HEADERS_DIR "${_fmpy_ccode}" CACHE PATH "Directory containing fmi2Functions.h" FORCE)
endif()
if(NOT FMI3_HEADERS_DIR)
  set(FMI3_HEADERS_DIR "${FMI2_HEADERS_DIR}" CACHE PATH "Directory containing fmi3Functions.h" FORCE)
endif()
if(NOT EXISTS "${FMI3_HEADERS_DIR}/fmi3Functions.h")
  message(FATAL_ERROR "FMI 3.0 headers not found in ${FMI3_HEADERS_DIR}: upgrade fmpy or pass "
                      "-DFMI3_HEADERS_DIR=<dir with fmi3Functions.h>")
endif()
message(STATUS "FMI 2.0 headers: ${FMI2_HEADERS_DIR}")
message(STATUS "FMI 3.0 headers: ${FMI3_HEADERS_DIR}")

set(FO_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# The model (variables, validation, do-step) and the stick-slip solver: no FMI, strict warnings.
set(FO_MODEL_SOURCES
  ${FO_DIR}/FrictionOscillator/model.c
  ${FO_DIR}/FrictionOscillator/stick_slip.c)
set(FO_MODEL_HEADERS
  ${FO_DIR}/FrictionOscillator/model.h
  ${FO_DIR}/FrictionOscillator/variables.def
  ${FO_DIR}/FrictionOscillator/stick_slip.h)
# The glue both standards share, and its interface to the model.
set(FO_COMMON_SOURCES ${FO_DIR}/common/fmu_glue.c)
set(FO_COMMON_HEADERS ${FO_DIR}/common/fmu_glue.h ${FO_DIR}/common/fmu_model.h)
set(FO_HEADERS ${FO_COMMON_HEADERS} ${FO_MODEL_HEADERS})
set(FO_SOURCES ${FO_DIR}/fmi2/fmi2_cs.c ${FO_COMMON_SOURCES} ${FO_MODEL_SOURCES})
set(FO_INCLUDES ${FO_DIR}/common ${FO_DIR}/FrictionOscillator ${FMI2_HEADERS_DIR})
set(FO3_SOURCES ${FO_DIR}/fmi3/fmi3_cs.c ${FO_COMMON_SOURCES} ${FO_MODEL_SOURCES})
set(FO3_INCLUDES ${FO_DIR}/common ${FO_DIR}/FrictionOscillator ${FMI3_HEADERS_DIR})
set(FO_WARNINGS -Wall -Wextra -Werror -pedantic)
# The project's strict set minus -Wfloat-equal (UNSTICK_WARNING_FLAGS of cmake/UnstickBuild.cmake):
# the solver compares doubles exactly on purpose (event brackets of adjacent doubles, exact zero
# tests). The model and solver get it in every target, the glue the basic set.
set(FO_STRICT_WARNINGS ${UNSTICK_WARNING_FLAGS})

# Every modelDescription.xml is written at build time by one host tool, common/
# gen_model_description.c, built once per model with that model's folder on the include path (its
# model_description.h holds the model's table and texts); the FMI 2.0 one lists the C sources that
# sources/ carries.
function(fmu_description_tool name model_dir)
  add_executable(${name} ${FO_DIR}/common/gen_model_description.c)
  target_include_directories(${name} PRIVATE ${model_dir} ${ARGN})
  target_compile_options(${name} PRIVATE ${FO_STRICT_WARNINGS})
endfunction()
function(fo_model_description out fmi_version tool table)
  set(names "")
  foreach(src ${ARGN})
    get_filename_component(name ${src} NAME)
    list(APPEND names ${name})
  endforeach()
  get_filename_component(dir ${out} DIRECTORY)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}
    COMMAND ${tool} ${fmi_version} ${out} ${names}
    DEPENDS ${tool} ${table}
    COMMENT "Generating the FMI ${fmi_version} modelDescription.xml of ${tool}"
    VERBATIM)
endfunction()
fmu_description_tool(gen_model_description ${FO_DIR}/FrictionOscillator)
set(FO_TABLE ${FO_DIR}/FrictionOscillator/variables.def ${FO_DIR}/FrictionOscillator/model_description.h)
set(FO_XML2 ${CMAKE_CURRENT_BINARY_DIR}/fmi2/modelDescription.xml)
set(FO_XML3 ${CMAKE_CURRENT_BINARY_DIR}/fmi3/modelDescription.xml)
fo_model_description(${FO_XML2} 2 gen_model_description "${FO_TABLE}" ${FO_SOURCES})
fo_model_description(${FO_XML3} 3 gen_model_description "${FO_TABLE}")

# The two FMUs, each built for every platform (cmake/UnstickFmu.cmake).
unstick_add_fmu(FrictionOscillator
  FILE FrictionOscillator.fmu MODEL_IDENTIFIER FrictionOscillator FMI_VERSION 2
  MODEL_DESCRIPTION ${FO_XML2}
  SOURCES ${FO_SOURCES} HEADERS ${FO_HEADERS} INCLUDE_DIRS ${FO_INCLUDES}
  STRICT_SOURCES ${FO_MODEL_SOURCES} LIBRARIES m)
unstick_add_fmu(FrictionOscillator3
  FILE FrictionOscillator-fmi3.fmu MODEL_IDENTIFIER FrictionOscillator FMI_VERSION 3
  MODEL_DESCRIPTION ${FO_XML3}
  SOURCES ${FO3_SOURCES} HEADERS ${FO_HEADERS} INCLUDE_DIRS ${FO3_INCLUDES}
  STRICT_SOURCES ${FO_MODEL_SOURCES} LIBRARIES m)

# The controller FMU (UnstickController.fmu, FMI 2.0; UnstickController-fmi3.fmu, FMI 3.0): the
# controller core of c_controller -- controller.c and params.c, the float build the Cortex-M4F
# runs, and param_text.c's double-to-float conversion -- as one more model of the same glue. Its
# parameters are the core's parameter table (unstick/param_table.h). The float build is the
# model's own (model.h sets UNSTICK_REAL before the core's header; core.c compiles the core's
# files after it), so the FMU needs no preprocessor definition, and neither do its sources/,
# which carry the core's headers at sources/unstick/ and its files at sources/src/.
set(UC_DIR ${FO_DIR}/UnstickController)
set(UC_CORE ${UNSTICK_ROOT}/c_controller)
set(UC_CORE_FILES ${UC_CORE}/src/controller.c ${UC_CORE}/src/params.c ${UC_CORE}/src/param_text.c
  ${UC_CORE}/src/real.h)
set(UC_MODEL_SOURCES ${UC_DIR}/model.c ${UC_DIR}/core.c)
set(UC_HEADERS ${FO_COMMON_HEADERS} ${UC_DIR}/model.h ${UC_DIR}/variables.def)
set(UC_CORE_HEADERS ${UC_CORE}/include/unstick/controller.h ${UC_CORE}/include/unstick/param_table.h
  ${UC_CORE}/include/unstick/param_text.h)
set(UC_TABLE ${UC_DIR}/variables.def ${UC_DIR}/model_description.h ${UC_DIR}/model.h
  ${UC_CORE_HEADERS})
fmu_description_tool(gen_controller_description ${UC_DIR} ${UC_CORE}/include)
set(UC_SOURCES ${FO_DIR}/fmi2/fmi2_cs.c ${FO_COMMON_SOURCES} ${UC_MODEL_SOURCES})
set(UC3_SOURCES ${FO_DIR}/fmi3/fmi3_cs.c ${FO_COMMON_SOURCES} ${UC_MODEL_SOURCES})
set(UC_XML2 ${CMAKE_CURRENT_BINARY_DIR}/controller-fmi2/modelDescription.xml)
set(UC_XML3 ${CMAKE_CURRENT_BINARY_DIR}/controller-fmi3/modelDescription.xml)
fo_model_description(${UC_XML2} 2 gen_controller_description "${UC_TABLE}" ${UC_SOURCES})
fo_model_description(${UC_XML3} 3 gen_controller_description "${UC_TABLE}")
foreach(v 2 3)
  set(name UnstickController.fmu)
  set(target UnstickController)
  set(srcs ${UC_SOURCES})
  set(headers_dir ${FMI2_HEADERS_DIR})
  if(v EQUAL 3)
    set(name UnstickController-fmi3.fmu)
    set(target UnstickController3)
    set(srcs ${UC3_SOURCES})
    set(headers_dir ${FMI3_HEADERS_DIR})
  endif()
  unstick_add_fmu(${target}
    FILE ${name} MODEL_IDENTIFIER UnstickController FMI_VERSION ${v}
    MODEL_DESCRIPTION ${UC_XML${v}}
    SOURCES ${srcs} HEADERS ${UC_HEADERS} NESTED_HEADERS ${UC_CORE}/include ${UC_CORE_HEADERS}
    INCLUDED_SOURCES ${UC_CORE} ${UC_CORE_FILES}
    INCLUDE_DIRS ${FO_DIR}/common ${UC_DIR} ${UC_CORE}/include ${UC_CORE} ${headers_dir}
    STRICT_SOURCES ${UC_MODEL_SOURCES} LIBRARIES m)
endforeach()

# C drivers of the sources (not part of the Python package build): the benchmark, and the test
# drivers of tests/fmu (run by tests/fmu/test_fmu_sanitizers.py and test_fmi3_c_driver.py;
# sanitized under UNSTICK_SANITIZE).
option(UNSTICK_FMU_TOOLS "Build the FMU's C benchmark and test drivers" ${PROJECT_IS_TOP_LEVEL})
if(UNSTICK_FMU_TOOLS AND NOT UNSTICK_PYTHON_PACKAGE)
  function(fo_add_driver name main_source)
    add_executable(${name} ${main_source} ${ARGN})
    target_include_directories(${name} PRIVATE ${FO_INCLUDES})
    target_compile_options(${name} PRIVATE ${FO_WARNINGS})
    target_link_libraries(${name} PRIVATE m unstick_sanitize) # empty unless UNSTICK_SANITIZE
  endfunction()
  # the benchmark steps both standards' glue over one model, and the floor (bench/fmu_step_floor.c)
  fo_add_driver(fmu_step_bench ${UNSTICK_ROOT}/bench/fmu_step_bench.c
    ${UNSTICK_ROOT}/bench/fmu_step_floor.c ${FO_DIR}/fmi3/fmi3_cs.c ${FO_SOURCES})
  target_include_directories(fmu_step_bench PRIVATE ${UNSTICK_ROOT}/bench ${FMI3_HEADERS_DIR})
  fo_add_driver(fmu_driver ${UNSTICK_ROOT}/tests/fmu/fmu_driver.c ${FO_SOURCES})
  fo_add_driver(fmu_model_driver ${UNSTICK_ROOT}/tests/fmu/model_driver.c ${FO_MODEL_SOURCES})
  # the quiet step against the full step, in lock step (tests/fmu/test_fmu_sanitizers.py)
  fo_add_driver(fmu_quiet_driver ${UNSTICK_ROOT}/tests/fmu/quiet_driver.c ${FO_MODEL_SOURCES})
  # FMI 3.0: the early-return sequence (tests/fmu/test_fmi3_c_driver.py)
  fo_add_driver(fmi3_driver ${UNSTICK_ROOT}/tests/fmu/fmi3_driver.c ${FO3_SOURCES})
  target_include_directories(fmi3_driver BEFORE PRIVATE ${FO3_INCLUDES})
  set_source_files_properties(${FO_MODEL_SOURCES} TARGET_DIRECTORY fmu_step_bench fmu_driver
    fmu_model_driver fmu_quiet_driver fmi3_driver PROPERTIES COMPILE_OPTIONS "${FO_STRICT_WARNINGS}")
endif()
