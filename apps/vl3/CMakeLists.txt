# The `vl3` command: main.cpp is the MPI session and dispatch; one file per command (render, serve,
# info, model, bench) parses its flags; commands.cpp and model_*.cpp / bench_*.cpp run them.
add_executable(vl3 main.cpp render_command.cpp serve_command.cpp info_command.cpp scene_flags.cpp flag_lists.cpp model_cli.cpp
               bench_cli.cpp commands.cpp model_commands.cpp model_calibrate.cpp model_validate.cpp bench_backends.cpp
               bench_quality.cpp plot.cpp)
target_link_libraries(vl3 PRIVATE vl3_all vl3_model vl3_comm CLI11::CLI11)
if(VL3_HAVE_MPI)
  target_link_libraries(vl3 PRIVATE vl3_comm_mpi)
  target_compile_definitions(vl3 PRIVATE VL3_WITH_MPI)
endif()
if(VL3_HAVE_SERVE)
  target_link_libraries(vl3 PRIVATE vl3_serve)
  target_compile_definitions(vl3 PRIVATE VL3_WITH_SERVE)
endif()
vl3_target_warnings(vl3)
# The command's own files parse flags and drive the libraries: none is a hot path. At -O1 they
# build in two thirds of the time (bench/build_times.sh vl3): CLI11, header-only in Debian's
# 2.1, defines its validators in its header, and -O3 optimises them again in every file.
target_compile_options(vl3 PRIVATE $<$<CONFIG:Release>:-O1>)
