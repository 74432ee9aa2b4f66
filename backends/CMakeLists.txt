# One folder per Renderer backend; each declares its option, settings, tests and registration.
# Every folder here with a CMakeLists.txt is one (a backend's priority, not the folder order,
# decides what "auto" picks).
vl3_add_component_folders(EXAMPLES backends)
