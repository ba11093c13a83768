# bench_serve drives `facetoon serve` over HTTP (libcurl) and also renders
# in-process through the pipeline for the reference figure.
if(TARGET bench_serve)
  if(NOT TARGET PkgConfig::CURL)
    pkg_check_modules(CURL REQUIRED IMPORTED_TARGET libcurl)
  endif()
  target_link_libraries(bench_serve PRIVATE PkgConfig::CURL PkgConfig::CJSON)
  target_include_directories(bench_serve PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(bench_serve PRIVATE FT_CLI="$<TARGET_FILE:facetoon>"
    FT_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp_bench_serve")
  add_dependencies(bench_serve facetoon)
endif()
