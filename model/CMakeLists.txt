# vl3 model: the paper's equations and their refinements, calibration fits from frame
# records, predictions, and the model's choice for --compositor auto.
add_library(vl3_model STATIC src/compositor_choice.cpp src/model.cpp src/model_calibration.cpp src/model_geometry.cpp)
add_library(vl3::model ALIAS vl3_model)
target_include_directories(vl3_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_model PUBLIC vl3_pipeline vl3_all)
vl3_target_warnings(vl3_model)
