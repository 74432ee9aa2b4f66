# vl3 serve: the interactive and streaming server: HTTP and WebSocket by Boost.Beast (headers
# only, in http_server.cpp alone), JPEG by TurboJPEG, and the viewer page embedded at build
# time. Option VL3_SERVE OFF|AUTO|ON; without it `vl3 serve` says what to install.
vl3_component_option(VL3_SERVE "the interactive server, vl3 serve" AUTO)
set(VL3_HAVE_SERVE OFF PARENT_SCOPE)
if(VL3_SERVE STREQUAL "OFF")
  set_property(GLOBAL APPEND PROPERTY VL3_SUMMARY "serve: OFF (VL3_SERVE=OFF)")
  return()
endif()
find_package(Boost 1.70 QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(TURBOJPEG QUIET IMPORTED_TARGET libturbojpeg)
endif()
if(NOT Boost_FOUND OR NOT TURBOJPEG_FOUND)
  set(missing "")
  if(NOT Boost_FOUND)
    list(APPEND missing libboost-dev)
  endif()
  if(NOT TURBOJPEG_FOUND)
    list(APPEND missing libturbojpeg0-dev)
  endif()
  list(JOIN missing ", " missing)
  if(VL3_SERVE STREQUAL "ON")
    message(FATAL_ERROR "VL3_SERVE=ON needs ${missing}")
  endif()
  set_property(GLOBAL APPEND PROPERTY VL3_SUMMARY "serve: OFF (not found: ${missing})")
  return()
endif()

set(viewer ${CMAKE_CURRENT_SOURCE_DIR}/viewer/index.html ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.js
    ${CMAKE_CURRENT_SOURCE_DIR}/viewer/tf_editor.js ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.css
    ${CMAKE_CURRENT_SOURCE_DIR}/viewer/frames.js ${CMAKE_CURRENT_SOURCE_DIR}/viewer/wall.html
    ${CMAKE_CURRENT_SOURCE_DIR}/viewer/wall.js)
vl3_embed_text(${CMAKE_CURRENT_BINARY_DIR}/embedded_viewer.cpp NAMESPACE vl3::serve::assets FILES ${viewer})
add_library(vl3_serve STATIC src/client_message.cpp src/frame_pieces.cpp src/http_server.cpp src/interaction.cpp
            src/jpeg.cpp src/outbox.cpp src/view_server.cpp src/viewer_assets.cpp src/wall.cpp src/wire.cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_viewer.cpp)
add_library(vl3::serve ALIAS vl3_serve)
target_include_directories(vl3_serve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_serve PUBLIC vl3_pipeline vl3_model PRIVATE Boost::headers PkgConfig::TURBOJPEG Threads::Threads)
vl3_target_warnings(vl3_serve)
set_property(GLOBAL APPEND PROPERTY VL3_SUMMARY "serve: ON")
set(VL3_HAVE_SERVE ON PARENT_SCOPE)

if(VL3_BUILD_TESTS)
  # The server as a client meets it (a child vl3 serve, HTTP, WebSocket): tests and bench/bench_serve.
  add_library(vl3_serve_test_client STATIC tests/websocket_client.cpp)
  target_include_directories(vl3_serve_test_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(vl3_serve_test_client PUBLIC vl3_serve vl3_test_support PRIVATE Boost::headers)
  vl3_target_warnings(vl3_serve_test_client RELAXED)
  vl3_add_test_suite(vl3_serve_tests LABELS serve SOURCES tests/serve_unit_test.cpp tests/serve_test.cpp
                     tests/wall_test.cpp)
  target_link_libraries(vl3_serve_tests PRIVATE vl3_serve_test_client PkgConfig::TURBOJPEG)
  add_dependencies(vl3_serve_tests vl3)
  if(VL3_HAVE_MPI)
    vl3_add_test_suite(vl3_serve_mpi_tests LABELS "serve;mpi" SOURCES tests/serve_mpi_test.cpp
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    target_link_libraries(vl3_serve_mpi_tests PRIVATE vl3_serve_test_client)
    target_compile_definitions(vl3_serve_mpi_tests PRIVATE VL3_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    add_dependencies(vl3_serve_mpi_tests vl3)
  endif()
endif()

# The viewer in a real browser: Debian's Chromium driven by playwright-core (serve/tests/browser,
# `npm ci` by scripts/setup.sh test) under node --test. Screenshots in build/<preset>/screenshots.
if(VL3_BUILD_TESTS)
  find_program(VL3_NODE node)
  if(NOT VL3_NODE)
    set(VL3_NODE node)  # the test then fails naming it, rather than be left out
  endif()
  add_test(NAME ServeBrowser.Viewer COMMAND ${VL3_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/tests/browser/viewer.test.mjs)
  add_test(NAME ServeBrowser.Wall COMMAND ${VL3_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/tests/browser/wall.test.mjs)
  # A browser of five pages and a server is two cores' work: ctest -j2 runs each alone (the wall's
  # tiles missed their 15 s waits with other tests and a build beside them).
  set_tests_properties(ServeBrowser.Viewer ServeBrowser.Wall PROPERTIES LABELS "serve;browser" TIMEOUT 240
                       PROCESSORS 2
                       ENVIRONMENT "VL3_BINARY=$<TARGET_FILE:vl3>;VL3_SCREENSHOTS=${CMAKE_BINARY_DIR}/screenshots")
endif()
