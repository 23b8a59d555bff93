# The cascaded PD law of examples/plugins/pd written in C++ with the header-only layer
# dobibs/plugin.hpp: builds against an installed dobibs-sim
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
# and gives build/libpd_cpp.so for controller.plugin.library (docs/plugins.md).
cmake_minimum_required(VERSION 3.25)
project(dobibs_pd_cpp_plugin LANGUAGES CXX)

find_package(dobibs 0.1 REQUIRED)

add_library(pd_cpp MODULE pd.cpp)
target_compile_features(pd_cpp PRIVATE cxx_std_17)
target_link_libraries(pd_cpp PRIVATE dobibs::plugin)
set_target_properties(pd_cpp PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
