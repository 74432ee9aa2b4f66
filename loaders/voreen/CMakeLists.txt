# Loader 'voreen' (Voreen .vvd headers), parsed with Debian's expat through the loaders' XML
# toolkit.
vl3_component_option(VL3_LOADER_VOREEN "Voreen .vvd header loader" AUTO)
vl3_component_packages(KIND Loader NAME voreen OPTION VL3_LOADER_VOREEN RESULT voreen_usable
                       REASON "expat not found (libexpat1-dev)" PACKAGES EXPAT)
if(NOT voreen_usable)
  return()
endif()
add_library(vl3_loader_voreen STATIC voreen_loader.cpp)
target_link_libraries(vl3_loader_voreen PUBLIC vl3_loader_common PRIVATE vl3_loader_xml)
vl3_target_warnings(vl3_loader_voreen)
vl3_add_component(KIND Loader NAME voreen FUNCTION registerVoreenLoader LIBRARY vl3_loader_voreen
                  OPTION VL3_LOADER_VOREEN ENABLED ON TESTS tests/voreen_test.cpp)
