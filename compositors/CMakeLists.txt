# One folder per compositing algorithm; common/ holds the region exchange they share.
add_subdirectory(common)
add_subdirectory(comm)
set(VL3_HAVE_MPI ${VL3_HAVE_MPI} PARENT_SCOPE)
foreach(compositor serial_direct_send parallel_direct_send binary_swap radix_k)
  add_subdirectory(${compositor})
endforeach()
