# An out-of-tree controller plug-in: builds against an installed dobibs-sim
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
# and gives build/libpd.so for controller.plugin.library (docs/plugins.md).
cmake_minimum_required(VERSION 3.25)
project(dobibs_pd_plugin LANGUAGES C)

find_package(dobibs 0.1 REQUIRED)

add_library(pd MODULE pd.c)
target_link_libraries(pd PRIVATE dobibs::plugin m)
set_target_properties(pd PROPERTIES PREFIX "lib" C_VISIBILITY_PRESET hidden)
