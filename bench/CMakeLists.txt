# Benchmarks: bench/bench_<name>.c each become one program linked against the
# whole library. They print figures; they assert nothing. C++ harnesses that
# run reference implementations are added only when those are installed.
file(GLOB FT_BENCH_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
get_filename_component(FT_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
foreach(src ${FT_BENCH_SRCS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE facetoon_static Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" FT_SHARED_DIR="${FT_SHARED_DIR}"
    FT_DATA_DIR="${CMAKE_SOURCE_DIR}/data" FT_BUILD_DIR="${CMAKE_BINARY_DIR}")
endforeach()
file(GLOB FT_BENCH_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${FT_BENCH_CMAKE})
  include(${f})
endforeach()
# bench_encode measures libav* directly too (libfacetoon loads its video
# module at run time)
target_link_libraries(bench_encode PRIVATE PkgConfig::AV)
# bench_drive reads clips with libav* itself
if(TARGET bench_drive)
  target_link_libraries(bench_drive PRIVATE PkgConfig::AV)
endif()
