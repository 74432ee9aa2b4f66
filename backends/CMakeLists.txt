# One folder per Renderer backend; each declares its option and registration function.
add_subdirectory(reference)
add_subdirectory(tbb)
add_subdirectory(opencl)
add_subdirectory(glsl)
