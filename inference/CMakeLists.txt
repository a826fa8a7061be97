# mvpd::inference — MvP in LibTorch. model/ (mvpd::inference_model) is the torch-free model
# description and config reader; core/ (mvpd::inference_core) needs LibTorch only; this target
# adds OpenCV image loading / exact warpAffine, the calibration adapter and the torch-free
# Pipeline facade used by service/. Its headers (mvpd/inference/*.hpp) never include ATen.
# options/ (mvpd::inference_options): the rig's inference section, which config parses into.
add_subdirectory(options)

find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# Torch's imported targets are directory-scoped; tests/ and service/ link through them.
get_property(mvpd_torch_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(t IN LISTS mvpd_torch_targets)
  set_target_properties(${t} PROPERTIES IMPORTED_GLOBAL TRUE)
endforeach()

add_subdirectory(model)
add_subdirectory(core)
add_subdirectory(standalone)

add_library(mvpd_inference
  src/image.cpp
  src/cameras.cpp
  src/pipeline.cpp
  src/model_init.cpp
  src/bench.cpp
  src/peak_triangulation.cpp)
add_library(mvpd::inference ALIAS mvpd_inference)
target_include_directories(mvpd_inference PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_inference
  PUBLIC mvpd::base mvpd::calibration mvpd::inference_model mvpd::inference_options opencv_core
  PRIVATE mvpd::inference_core yaml-cpp opencv_imgproc opencv_imgcodecs)
target_compile_options(mvpd_inference PRIVATE -Wall -Wextra -Wno-unused-parameter)

if(MVPD_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
endif()
