# OpenCL backend: ray casting kernels for any OpenCL device (PoCL on CPUs here).
# Option VL3_BACKEND_OPENCL; kernels are embedded in the binary at build time.
vl3_component_settings(FUNCTION declareOpenclSettings SOURCE settings.cpp)
vl3_component_option(VL3_BACKEND_OPENCL "OpenCL ray caster" AUTO)
set(reason "OpenCL not found (ocl-icd-opencl-dev, opencl-headers, opencl-clhpp-headers)")
vl3_component_packages(KIND Backend NAME opencl OPTION VL3_BACKEND_OPENCL RESULT opencl_usable
                       REASON "${reason}" PACKAGES OpenCL)
if(NOT opencl_usable)
  return()
endif()
find_path(VL3_OPENCL_HPP CL/opencl.hpp)  # the C++ bindings (opencl-clhpp-headers)
if(NOT VL3_OPENCL_HPP)
  if(VL3_BACKEND_OPENCL STREQUAL "ON")
    message(FATAL_ERROR "VL3_BACKEND_OPENCL=ON: ${reason}")
  endif()
  vl3_add_component(KIND Backend NAME opencl OPTION VL3_BACKEND_OPENCL ENABLED OFF REASON "${reason}")
  return()
endif()
get_target_property(render_dir vl3_render SOURCE_DIR)
set(kernels ${render_dir}/include/vl3/render/device/layout.h ${CMAKE_CURRENT_SOURCE_DIR}/kernels/raycast.cl)
vl3_embed_text(${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp NAMESPACE vl3::opencl::embedded FILES ${kernels})
add_library(vl3_backend_opencl STATIC opencl_renderer.cpp cl_runtime.cpp
            ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp PROPERTIES
                            COMPILE_OPTIONS "-Wno-overlength-strings")
target_include_directories(vl3_backend_opencl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vl3_backend_opencl PUBLIC vl3_render PRIVATE OpenCL::OpenCL)
vl3_target_warnings(vl3_backend_opencl)
vl3_add_component(KIND Backend NAME opencl FUNCTION registerOpenclBackend LIBRARY vl3_backend_opencl
                  OPTION VL3_BACKEND_OPENCL ENABLED ON TESTS tests/opencl_test.cpp tests/mirrors_test.cpp)
