# Optional C++ reference harness for bench_shape: dlib's 68-point
# regression-tree shape predictor (libdlib-dev + libdlib-data) against the
# facetoon ASM on the same faces in the same run. Built only when dlib is
# installed (pkg-config dlib-1).
if(PKG_CONFIG_FOUND)
  pkg_check_modules(FT_DLIB QUIET IMPORTED_TARGET dlib-1)
endif()
if(FT_DLIB_FOUND)
  enable_language(CXX)
  add_executable(bench_shape_dlib ${CMAKE_CURRENT_SOURCE_DIR}/bench_shape_dlib.cpp)
  set_target_properties(bench_shape_dlib PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_include_directories(bench_shape_dlib PRIVATE ${FT_DLIB_INCLUDE_DIRS})
  # the libraries after the objects (the imported target puts some first)
  target_link_libraries(bench_shape_dlib PRIVATE facetoon_static ${FT_DLIB_LDFLAGS} Threads::Threads)
  target_compile_definitions(bench_shape_dlib PRIVATE FT_SHARED_DIR="${FT_SHARED_DIR}")
endif()
