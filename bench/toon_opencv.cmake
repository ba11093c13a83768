# Optional C++ reference for bench_toon: OpenCV bilateral filter + Canny on
# the same frame. Built only when libopencv-dev (pkg-config opencv4) exists.
if(PKG_CONFIG_FOUND)
  pkg_check_modules(FT_OPENCV_TOON QUIET IMPORTED_TARGET opencv4)
endif()
if(FT_OPENCV_TOON_FOUND)
  enable_language(CXX)
  add_executable(bench_toon_opencv ${CMAKE_CURRENT_SOURCE_DIR}/bench_toon_opencv.cpp)
  set_target_properties(bench_toon_opencv PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_link_libraries(bench_toon_opencv PRIVATE facetoon_static PkgConfig::FT_OPENCV_TOON Threads::Threads)
  target_compile_definitions(bench_toon_opencv PRIVATE FT_DATA_DIR="${CMAKE_SOURCE_DIR}/data" FT_SHARED_DIR="${FT_SHARED_DIR}")
endif()
