# The model plugins and the shared numeric library they use. Everything
# compiled here is hidden by default: a plugin exports bct_plugin_entry only
# (bct_plugin.h), whatever object libraries it is made of.
set(CMAKE_C_VISIBILITY_PRESET hidden)
add_subdirectory(common)
add_subdirectory(mechanics)
add_subdirectory(healing)
add_subdirectory(tgf)
add_subdirectory(io)
