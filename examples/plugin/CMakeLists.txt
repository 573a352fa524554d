# examples/plugin: a healing plugin built outside bct's tree against the
# installed SDK:
#   cmake -S examples/plugin -B b -DCMAKE_PREFIX_PATH=PREFIX && cmake --build b
# gives b/shrink.so; run it with BCT_PLUGIN_PATH=b bct run examples/plugin/shrink.ini
cmake_minimum_required(VERSION 3.18)
project(bct-shrink C)
find_package(bct 0.3 REQUIRED)
bct_add_plugin(shrink shrink.c)
target_link_libraries(shrink PRIVATE m)
