# Loader 'dicom': DICOM series (a folder or a list of slices) through Debian's DCMTK.
vl3_component_option(VL3_LOADER_DICOM "DICOM series loader" AUTO)
vl3_component_packages(KIND Loader NAME dicom OPTION VL3_LOADER_DICOM RESULT dicom_usable
                       REASON "DCMTK not found (libdcmtk-dev)" PACKAGES DCMTK)
if(NOT dicom_usable)
  return()
endif()
add_library(vl3_loader_dicom STATIC dicom_loader.cpp)
target_link_libraries(vl3_loader_dicom PUBLIC vl3_loader_common PRIVATE DCMTK::dcmdata DCMTK::dcmjpeg DCMTK::oflog)
vl3_target_warnings(vl3_loader_dicom)
vl3_add_component(KIND Loader NAME dicom FUNCTION registerDicomLoader LIBRARY vl3_loader_dicom OPTION VL3_LOADER_DICOM
                  ENABLED ON TESTS tests/dicom_test.cpp TEST_LIBRARIES DCMTK::dcmdata DCMTK::oflog)
