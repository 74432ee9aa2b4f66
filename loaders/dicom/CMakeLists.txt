# Loader 'dicom': DICOM series (a folder or a list of slices) through Debian's GDCM.
vl3_component_option(VL3_LOADER_DICOM "DICOM series loader" AUTO)
vl3_component_packages(KIND Loader NAME dicom OPTION VL3_LOADER_DICOM RESULT dicom_usable
                       REASON "GDCM not found (libgdcm-dev)" PACKAGES GDCM)
if(NOT dicom_usable)
  return()
endif()
add_library(vl3_loader_dicom STATIC dicom_loader.cpp)
target_include_directories(vl3_loader_dicom SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
target_link_libraries(vl3_loader_dicom PUBLIC vl3_core PRIVATE gdcmMSFF)
vl3_target_warnings(vl3_loader_dicom)
vl3_add_component(KIND Loader NAME dicom FUNCTION registerDicomLoader LIBRARY vl3_loader_dicom OPTION VL3_LOADER_DICOM
                  ENABLED ON)
