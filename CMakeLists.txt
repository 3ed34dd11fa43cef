cmake_minimum_required(VERSION 3.18)
project(swrl_rlpd_kernels LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# The mujoco wheel ships headers and libmujoco.so.<version> but no CMake config: locate them
# through the installed (build-requirement) mujoco package.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import mujoco, os; print(os.path.dirname(mujoco.__file__))"
  OUTPUT_VARIABLE MUJOCO_PKG_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
file(GLOB MUJOCO_LIBRARY "${MUJOCO_PKG_DIR}/libmujoco.so.*")
if(NOT MUJOCO_LIBRARY)
  message(FATAL_ERROR "libmujoco.so.* not found in ${MUJOCO_PKG_DIR}")
endif()
list(GET MUJOCO_LIBRARY 0 MUJOCO_LIBRARY)
get_filename_component(MUJOCO_SONAME "${MUJOCO_LIBRARY}" NAME)
message(STATUS "MuJoCo: ${MUJOCO_LIBRARY} (headers ${MUJOCO_PKG_DIR}/include)")

pybind11_add_module(_hybrid_controller MODULE swrl_rlpd/envs/controller/hybrid_controller.cpp)
target_include_directories(_hybrid_controller PRIVATE "${MUJOCO_PKG_DIR}/include")
target_link_directories(_hybrid_controller PRIVATE "${MUJOCO_PKG_DIR}")
target_link_libraries(_hybrid_controller PRIVATE "-l:${MUJOCO_SONAME}")
# -fno-math-errno: sqrt inlines to one instruction (errno is never read; isfinite still works).
target_compile_options(_hybrid_controller PRIVATE -O3 -Wall -fno-math-errno)
# The build-time mujoco lives in a temporary build environment: resolve the library at run time
# from the installed site-packages/mujoco next to swrl_rlpd (and the package imports mujoco first).
set_target_properties(_hybrid_controller PROPERTIES
  BUILD_WITH_INSTALL_RPATH ON
  INSTALL_RPATH "$ORIGIN/../../../mujoco")
install(TARGETS _hybrid_controller LIBRARY DESTINATION swrl_rlpd/envs/controller)

# TQC's fused CPU kernels (numpy buffers through pybind11: no build against torch).
pybind11_add_module(_quantile_kernels MODULE swrl_rlpd/learners/quantile_kernels.cpp)
target_compile_options(_quantile_kernels PRIVATE -O3 -Wall -fno-math-errno)
install(TARGETS _quantile_kernels LIBRARY DESTINATION swrl_rlpd/learners)
