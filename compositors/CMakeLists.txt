# One folder per compositing algorithm; common/ holds the region exchange they share.
add_subdirectory(common)
foreach(compositor serial_direct_send parallel_direct_send binary_swap radix_k)
  add_subdirectory(${compositor})
endforeach()
