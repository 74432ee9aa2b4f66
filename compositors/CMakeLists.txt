# One folder per compositing algorithm; common/ holds the region exchange they share. Every other
# folder here with a CMakeLists.txt is a compositor (its priority, not the folder order, decides
# what "auto" picks).
add_subdirectory(common)
vl3_add_component_folders(EXAMPLES compositors)
