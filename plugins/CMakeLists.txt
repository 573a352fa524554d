# The model plugins and the shared numeric library they use.
add_subdirectory(common)
add_subdirectory(mechanics)
add_subdirectory(healing)
add_subdirectory(tgf)
add_subdirectory(io)
