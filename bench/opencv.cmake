# Optional C++ reference harness: OpenCV's own CascadeClassifier against
# facetoon's detector on the same images and cascades. Built only when
# libopencv-dev (pkg-config opencv4) is installed.
if(PKG_CONFIG_FOUND)
  pkg_check_modules(FT_OPENCV QUIET IMPORTED_TARGET opencv4)
endif()
if(FT_OPENCV_FOUND)
  enable_language(CXX)
  add_executable(bench_detect_opencv ${CMAKE_CURRENT_SOURCE_DIR}/bench_detect_opencv.cpp)
  set_target_properties(bench_detect_opencv PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_link_libraries(bench_detect_opencv PRIVATE facetoon_static PkgConfig::FT_OPENCV Threads::Threads)
  target_compile_definitions(bench_detect_opencv PRIVATE FT_SHARED_DIR="${FT_SHARED_DIR}")
endif()
