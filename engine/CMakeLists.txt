cmake_minimum_required(VERSION 3.18)
project(hybrid_impedance_engine LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)

# Pinocchio, Eigen, Boost and urdfdom come as cmeel wheels (libpinocchio, cmeel-eigen,
# cmeel-urdfdom-headers): each installs under <site-packages>/cmeel.prefix.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import os, sys; print(';'.join(sorted({os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))})))"
  OUTPUT_VARIABLE CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE)
list(APPEND CMAKE_PREFIX_PATH ${CMEEL_PREFIXES})
set(Boost_NO_WARN_NEW_VERSIONS ON)  # Boost comes from cmeel-boost, newer than this CMake
find_package(pinocchio REQUIRED)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

# The one unit that includes Pinocchio's algorithm headers (~35 s, ~1.9 GB, calling ABA and
# CRBA through libpinocchio's explicit instantiations); the rest of the engine sees it through
# arm.hpp and rebuilds in seconds.
add_library(hi_arm OBJECT cpp/arm.cpp)
set_target_properties(hi_arm PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hi_arm PUBLIC pinocchio::pinocchio_default)

# NOMINSIZE: nanobind would build the module with -Os, which costs the loop a third of its speed
nanobind_add_module(_engine NB_STATIC NOMINSIZE cpp/module.cpp cpp/closed_loop.cpp
                    cpp/pieces.cpp)
target_link_libraries(_engine PRIVATE hi_arm pinocchio::pinocchio_default Eigen3::Eigen)
# libpinocchio_default.so lives in the cmeel prefix of the site-packages the engine is
# installed in; importing pinocchio first (the package's __init__) also loads it.
set_target_properties(_engine PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")

install(TARGETS _engine LIBRARY DESTINATION hybrid_impedance_engine)
