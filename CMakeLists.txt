cmake_minimum_required(VERSION 3.15...3.30)
project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(PkgConfig)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "pkg-config not found: install it with `apt-get install pkg-config`")
endif()
pkg_check_modules(ODE IMPORTED_TARGET ode)
if(NOT ODE_FOUND)
  message(FATAL_ERROR "ODE not found: install Debian's libode-dev (`apt-get install libode-dev`)")
endif()
find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

add_library(snakebot_sim STATIC cpp/snakebot_sim.cpp)
set_target_properties(snakebot_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(snakebot_sim PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)
target_link_libraries(snakebot_sim PUBLIC PkgConfig::ODE)

python_add_library(_core MODULE cpp/module.cpp cpp/bind_sim.cpp WITH_SOABI)
target_link_libraries(_core PRIVATE snakebot_sim pybind11::headers)
install(TARGETS _core DESTINATION snakebot)

# The C++-only benchmark loop over the same core (benchmarks/, `snakegp bench`).
add_executable(snakebot-core-bench cpp/bench_core.cpp)
target_link_libraries(snakebot-core-bench PRIVATE snakebot_sim)
target_compile_options(snakebot-core-bench PRIVATE -Wall -Wextra)
install(TARGETS snakebot-core-bench DESTINATION snakebot)
