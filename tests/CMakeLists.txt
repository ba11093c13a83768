# Every tests/test_<module>[_<topic>].c is one ctest test linked against
# ft_mod_<module> (or the whole library when <module> is not a module name).
# A test that needs data it cannot find exits 77 and is reported as skipped.
file(GLOB FT_TEST_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
get_filename_component(FT_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
foreach(src ${FT_TEST_SRCS})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^test_([a-z]+).*$" "\\1" mod ${name})
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/src)
  if(mod IN_LIST FT_MODULES)
    target_link_libraries(${name} PRIVATE ft_mod_${mod} PkgConfig::CMOCKA)
  else()
    target_link_libraries(${name} PRIVATE facetoon_static PkgConfig::CMOCKA)
  endif()
  target_compile_definitions(${name} PRIVATE
    FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    FT_SHARED_DIR="${FT_SHARED_DIR}"
    FT_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
    FT_CLI="$<TARGET_FILE:facetoon>"
    FT_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp_${name}")
  if(mod STREQUAL "cli")
    add_dependencies(${name} facetoon)
  endif()
  if(name STREQUAL "test_shape_ert")
    # three parts, run in parallel, each well under the timeout: the
    # cascade's tests, the component cascades' and the training on 1-3
    # threads (labelled threads below)
    add_test(NAME ${name} COMMAND ${name} cascade)
    add_test(NAME ${name}_components COMMAND ${name} components)
    add_test(NAME ${name}_threads COMMAND ${name} threads)
    set_tests_properties(${name}_components ${name}_threads PROPERTIES
      SKIP_RETURN_CODE 77 TIMEOUT 300)
  elseif(name STREQUAL "test_cli_safety")
    # two parts, run in parallel, each in its own temporary folder: the
    # runs that write on several threads beside the signal thread (labelled
    # threads below) and the other outputs' checks
    add_test(NAME ${name} COMMAND ${name} outputs)
    add_test(NAME ${name}_threads COMMAND ${name} threads)
    set_tests_properties(${name}_threads PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
# test_encode decodes the videos it writes with libav* itself (libfacetoon
# links none: its video module is loaded at run time)
target_link_libraries(test_encode PRIVATE PkgConfig::AV)
target_link_libraries(test_encode_stream PRIVATE PkgConfig::AV)
# ... and test_encode_avread writes its driver fixtures with libavformat
# (tests/ft_test_avmux.h) for the video module's readers
target_link_libraries(test_encode_avread PRIVATE PkgConfig::AV)
# the shared library exports its FT_API functions and nothing else
add_test(NAME check_exports COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.sh
  $<TARGET_FILE:facetoon_shared> ${CMAKE_SOURCE_DIR}/include)


# `facetoon serve`: the C API tests (test_serve_*.c) link the server's
# library; the browser test drives chromium through playwright-core.
foreach(src ${FT_TEST_SRCS})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^test_serve")
    target_link_libraries(${name} PRIVATE facetoon_serve PkgConfig::CURL)
    add_dependencies(${name} facetoon)
  endif()
endforeach()
find_program(FT_NODE node)
if(FT_NODE)
  add_test(NAME test_serve_browser
    COMMAND ${FT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/studio.test.js
            $<TARGET_FILE:facetoon> ${CMAKE_SOURCE_DIR}/data/astronaut.png)
else()
  add_test(NAME test_serve_browser
    COMMAND sh -c "echo 'SKIP: node is not installed (scripts/setup.sh)'; exit 77")
endif()
set_tests_properties(test_serve_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
# test_cli_drive reads the clips the tool writes with libav* itself
target_link_libraries(test_cli_drive PRIVATE PkgConfig::AV)
# ... and, as test_drive, writes its WAV fixtures with libsndfile itself (the
# library reads them through its module, facetoon-sndfile.so)
target_link_libraries(test_cli_drive PRIVATE PkgConfig::SNDFILE)
target_link_libraries(test_drive PRIVATE PkgConfig::SNDFILE)
# ... and decodes the driver clip it makes with `facetoon animate` through
# the library's video reader (encode/av_video.c)
target_link_libraries(test_drive PRIVATE ft_mod_encode)
# test_lazy_modules runs `facetoon serve` without its web server module
add_dependencies(test_lazy_modules facetoon)
# test_alloc_loaders counts libxml2's allocations too (the library reads XML
# cascades through its module, facetoon-xml.so)
target_link_libraries(test_alloc_loaders PRIVATE PkgConfig::XML2)
# test_shape_versions runs the model upgrade tool (tools/model_upgrade.c)
target_compile_definitions(test_shape_versions PRIVATE
  FT_MODEL_UPGRADE="$<TARGET_FILE:ft_model_upgrade>")
add_dependencies(test_shape_versions ft_model_upgrade)
# test_cli_camera runs `facetoon drive --camera` against a fake V4L2 webcam:
# tests/fakecam/fakecam.c, an LD_PRELOAD shim built here only (never
# installed, never linked into anything) and without the sanitizers, which
# a preloaded library cannot carry (the test preloads it before libasan).
add_library(ft_fakecam MODULE ${CMAKE_CURRENT_SOURCE_DIR}/fakecam/fakecam.c)
set_target_properties(ft_fakecam PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
target_compile_options(ft_fakecam PRIVATE -fno-sanitize=all)
target_link_options(ft_fakecam PRIVATE -fno-sanitize=all)
target_link_libraries(ft_fakecam PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_definitions(test_cli_camera PRIVATE FT_FAKECAM_SO="$<TARGET_FILE:ft_fakecam>")
add_dependencies(test_cli_camera ft_fakecam)

# LABEL threads: the tests that start threads on purpose, which .ci/run
# runs in a ThreadSanitizer build (FT_CTEST_ARGS="-L ^threads$"; README.md).
# A new test whose threads share the library's or the tool's state is
# listed here. Each, and what its threads do:
#   test_warp, test_anim      the library's worker pool (core/parallel.c):
#                             remap and map build on 2-8 threads
#   test_encode               PNG frames encoded 3 at a time on the pool
#   test_encode_stream        GIF, WebP, MP4 and PNG frame writers on 2
#                             threads, streaming and at finish
#   test_error                ft_last_error per thread; a pipeline on 2
#                             remap threads; the video module from a thread
#   test_detect               one detector shared by 4 threads
#   test_detect_lazy          the default detector's lazy cascades loaded by
#                             threads at once
#   test_detect_eyes          eye cascades loaded (or refused) while two
#                             threads search for eyes
#   test_shape                one shape model shared by 3 fitting threads
#   test_shape_ert_threads    the shape training's pool jobs on 1-3 threads
#   test_output               outputs opened from 4 threads at once (the
#                             temporaries' names), ft_output_stop beside
#                             writers, a FIFO's reader thread
#   test_encode_cli           the tool's batch workers (cli/batch.c) and its
#                             progress lines
#   test_cli_demo             an animate batch of several photos
#   test_cli_safety_threads   the signal thread's clean-up while batch
#                             workers and the pool write, and the progress
#                             bar's line it ends (cli/signals.c)
#   test_serve_units          the server's sessions and their locks
#   test_serve_api            `facetoon serve`: connection threads, shared
#                             detector and model, stop signals
#   test_serve_browser        the studio in chromium: a browser's
#                             overlapping requests (edits, uploads while
#                             frames play), the server stopped under it
# Not labelled, though threads run in them: test_shape_ert and
# test_shape_ert_components (more training on 2 threads, the component
# cascades' taking minutes under TSan), test_cli_camera (no thread of its
# own beyond the signal thread's atomic flag; a 20 fps camera in real
# time), test_pipeline (its one thread test, an error's detail per thread,
# is test_error's too), python_pytest (python/; its thread tests are
# test_detect_lazy's and a Python-level lock's) and the rest, which run the
# pool only through the encoders' default thread count (the machine's CPUs).
set_tests_properties(
  test_warp test_anim test_encode test_encode_stream test_error test_detect
  test_detect_lazy test_detect_eyes test_shape test_shape_ert_threads test_output
  test_encode_cli test_cli_demo test_cli_safety_threads test_serve_units
  test_serve_api test_serve_browser
  PROPERTIES LABELS threads)

ft_tsan_tests()   # FT_TSAN: the tests' TSAN_OPTIONS and timeouts (CMakeLists.txt)
