cmake_minimum_required(VERSION 3.18)
project(facetoon VERSION 0.2.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(FT_WERROR "Treat warnings as errors" OFF)
option(FT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FT_TSAN "Build with ThreadSanitizer (run with TSAN_OPTIONS=suppressions=tests/tsan.supp)" OFF)
option(FT_BUILD_TESTS "Build the test suite" ON)
option(FT_BUILD_BENCH "Build the benchmarks" ON)
option(FT_NATIVE "Tune for this machine's CPU (-march=native)" OFF)

include(GNUInstallDirs)
find_package(PkgConfig)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter
                    $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes>)
if(FT_WERROR)
  add_compile_options(-Werror)
endif()
if(FT_NATIVE)
  add_compile_options(-march=native)
endif()
if(FT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# ThreadSanitizer cannot share a process with ASan: one or the other.
# tests/tsan.supp names the reports that come from uninstrumented libraries
# (ctest's tests get it through TSAN_OPTIONS, tests/CMakeLists.txt).
if(FT_TSAN AND FT_SANITIZE)
  message(FATAL_ERROR "FT_TSAN and FT_SANITIZE are mutually exclusive "
    "(ThreadSanitizer and AddressSanitizer cannot run in one process): "
    "configure a separate build folder for each")
endif()
if(FT_TSAN)
  if(CMAKE_VERSION VERSION_LESS 3.22)
    message(FATAL_ERROR "FT_TSAN needs CMake 3.22 or later (the tests' "
      "TSAN_OPTIONS are set with ENVIRONMENT_MODIFICATION)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# In a ThreadSanitizer build, every test of the calling folder runs with the
# project's TSan options before the caller's own TSAN_OPTIONS (which win):
#  - suppressions: tests/tsan.supp, the reports from uninstrumented
#    libraries (each entry says why it is not ours);
#  - halt_on_error, second_deadlock_stack: stop at the first report, with
#    both stacks of a lock-order inversion;
#  - die_after_fork=0: tests fork children (the CLI, an out-of-memory
#    child) after the library's worker pool has started threads; the
#    children that start threads of their own are not refused;
#  - allocator_may_return_null=1: the out-of-memory tests want malloc's
#    NULL (glibc's answer), not TSan's abort.
# A report in the test's output fails it whatever its exit status: that of
# a child process whose status the test does not check (a server stopped
# with SIGTERM in the browser test) but whose stderr it shows.
# Timeouts are FT_TSAN_TIMEOUT_FACTOR times longer (TSan runs code 5-100x
# slower).
set(FT_TSAN_TIMEOUT_FACTOR 10 CACHE STRING "FT_TSAN: the tests' timeouts are multiplied by this")
function(ft_tsan_tests)
  if(NOT FT_TSAN)
    return()
  endif()
  set(opts "suppressions=${CMAKE_SOURCE_DIR}/tests/tsan.supp:halt_on_error=1")
  string(APPEND opts ":second_deadlock_stack=1:die_after_fork=0:allocator_may_return_null=1:")
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(t ${tests})
    get_test_property(${t} TIMEOUT tmo)
    if(NOT tmo)
      set(tmo 1500)   # ctest's default
    endif()
    math(EXPR tmo "${tmo} * ${FT_TSAN_TIMEOUT_FACTOR}")
    set_tests_properties(${t} PROPERTIES TIMEOUT ${tmo}
      ENVIRONMENT_MODIFICATION "TSAN_OPTIONS=string_prepend:${opts}"
      FAIL_REGULAR_EXPRESSION "WARNING: ThreadSanitizer:|ThreadSanitizer: reported")
  endforeach()
endfunction()

# ---------------------------------------------------------------------------
# Dependencies: every one is a Debian package; say which are missing.
# ---------------------------------------------------------------------------
set(FT_MISSING "")
macro(ft_pkg var pcname debpkg)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(${var} QUIET IMPORTED_TARGET ${pcname})
  endif()
  if(NOT ${var}_FOUND)
    list(APPEND FT_MISSING ${debpkg})
  endif()
endmacro()
if(NOT PKG_CONFIG_FOUND)
  list(APPEND FT_MISSING pkg-config)
endif()
ft_pkg(PNG libpng libpng-dev)
ft_pkg(JPEG libjpeg libjpeg62-turbo-dev)
ft_pkg(EXIF libexif libexif-dev)
ft_pkg(CJSON libcjson libcjson-dev)
ft_pkg(XML2 libxml-2.0 libxml2-dev)
ft_pkg(LAPACKE lapacke liblapacke-dev)
ft_pkg(WEBP "libwebp;libwebpmux;libwebpdemux" libwebp-dev)
ft_pkg(IMAGEQUANT imagequant libimagequant-dev)
ft_pkg(AV "libavformat;libavcodec;libavutil;libswscale" "libavformat-dev libavcodec-dev libswscale-dev")
ft_pkg(MHD libmicrohttpd libmicrohttpd-dev)
ft_pkg(AVIN "libavdevice;libswresample" "libavdevice-dev libswresample-dev")
ft_pkg(SNDFILE sndfile libsndfile1-dev)
ft_pkg(CAIRO cairo libcairo2-dev)
find_library(GIF_LIB gif)
find_path(GIF_INC gif_lib.h)
if(NOT GIF_LIB OR NOT GIF_INC)
  list(APPEND FT_MISSING libgif-dev)
endif()
# XXH3, the model file's checksum (src/shape/model_sum.c): the header only,
# inlined (nothing linked)
find_path(XXHASH_INC xxhash.h)
if(NOT XXHASH_INC)
  list(APPEND FT_MISSING libxxhash-dev)
endif()
if(FT_BUILD_TESTS)
  ft_pkg(CMOCKA cmocka libcmocka-dev)
  ft_pkg(CURL libcurl libcurl4-openssl-dev)
endif()
if(FT_MISSING)
  list(REMOVE_DUPLICATES FT_MISSING)
  string(REPLACE ";" " " FT_MISSING_STR "${FT_MISSING}")
  message(FATAL_ERROR
    "Missing Debian packages: ${FT_MISSING_STR}\n"
    "Install them with: sudo scripts/setup.sh (or apt-get install ${FT_MISSING_STR})")
endif()
add_library(ft_gif INTERFACE)
target_link_libraries(ft_gif INTERFACE ${GIF_LIB})
target_include_directories(ft_gif INTERFACE ${GIF_INC})

# ---------------------------------------------------------------------------
# Modules: one folder each under src/, every .c in it belongs to the module.
# Each module is an object library; ft_mod_<m> is a static archive of the
# module plus its dependencies' archives, for tests and tools that need only
# part of the library; libfacetoon holds all of them.
# ---------------------------------------------------------------------------
set(FT_MODULES "")
set(FT_ALL_LIBS "")
# data (models) found relative to libfacetoon's folder: BINDIR or LIBDIR
file(RELATIVE_PATH FT_BIN_TO_DATA ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR})
file(RELATIVE_PATH FT_LIB_TO_DATA ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR})
function(ft_module name)
  cmake_parse_arguments(M "" "" "DEPS;LIBS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.c
       ${CMAKE_SOURCE_DIR}/src/${name}/*.S)
  if(NOT srcs)
    set(stub ${CMAKE_BINARY_DIR}/ft_empty_${name}.c)
    file(WRITE ${stub} "typedef int ft__empty_${name};\n")
    set(srcs ${stub})
  endif()
  add_library(ft_obj_${name} OBJECT ${srcs})
  # only FT_API functions (include/facetoon/core.h) are exported
  set_target_properties(ft_obj_${name} PROPERTIES C_VISIBILITY_PRESET hidden)
  target_include_directories(ft_obj_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include
                             PRIVATE ${CMAKE_SOURCE_DIR}/src)
  # (no FT_SOURCE_DIR: the library never reads the source tree)
  target_compile_definitions(ft_obj_${name} PRIVATE
    FT_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/facetoon"
    FT_LIBDIR="${CMAKE_INSTALL_FULL_LIBDIR}" FT_LIBDIR_REL="${CMAKE_INSTALL_LIBDIR}"
    FT_BUILD_DIR="${CMAKE_BINARY_DIR}"
    FT_BIN_TO_DATA="${FT_BIN_TO_DATA}" FT_LIB_TO_DATA="${FT_LIB_TO_DATA}")
  target_link_libraries(ft_obj_${name} PUBLIC ${M_LIBS})
  add_library(ft_mod_${name} STATIC $<TARGET_OBJECTS:ft_obj_${name}>)
  target_include_directories(ft_mod_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include)
  set(deplibs "")
  foreach(d ${M_DEPS})
    list(APPEND deplibs ft_mod_${d})
  endforeach()
  target_link_libraries(ft_mod_${name} PUBLIC ${deplibs} ${M_LIBS})
  foreach(d ${M_DEPS})
    add_dependencies(ft_obj_${name} ft_mod_${d})
  endforeach()
  set(FT_MODULES ${FT_MODULES} ${name} PARENT_SCOPE)
  set(FT_ALL_LIBS ${FT_ALL_LIBS} ${M_LIBS} PARENT_SCOPE)
endfunction()

ft_module(core LIBS ${CMAKE_DL_LIBS} m)
ft_module(io DEPS core LIBS PkgConfig::PNG PkgConfig::JPEG PkgConfig::EXIF PkgConfig::CJSON)
ft_module(warp DEPS core LIBS Threads::Threads m)
ft_module(detect DEPS core io LIBS Threads::Threads m)
# The cascade XML reader (with libxml2) is the module facetoon-xml.so
# (detect/cascade_xml_api.h), loaded for a cascade without a compiled form.
add_library(facetoon_xml MODULE ${CMAKE_SOURCE_DIR}/src/ext/cascade_xml.c
  ${CMAKE_SOURCE_DIR}/src/detect/cascade_mem.c ${CMAKE_SOURCE_DIR}/src/core/alloc.c)
set_target_properties(facetoon_xml PROPERTIES OUTPUT_NAME facetoon-xml PREFIX ""
  C_VISIBILITY_PRESET hidden)
target_include_directories(facetoon_xml PRIVATE ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(facetoon_xml PRIVATE PkgConfig::XML2 Threads::Threads m)
if(NOT FT_SANITIZE)
  target_link_options(facetoon_xml PRIVATE -Wl,-z,defs)
endif()
install(TARGETS facetoon_xml LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/facetoon)
add_dependencies(ft_mod_detect facetoon_xml)
# the shape module's training makes closed-eye faces with the rig (src/shape/ert_closed.c)
ft_module(anim DEPS core io warp LIBS PkgConfig::CJSON m)
ft_module(shape DEPS core io warp detect anim LIBS ${CMAKE_DL_LIBS} Threads::Threads m)
# LAPACKE is dlopen()ed on first use (src/shape/lapack.h): only its header
target_include_directories(ft_obj_shape SYSTEM PRIVATE ${LAPACKE_INCLUDE_DIRS} ${XXHASH_INC})
ft_module(caricature DEPS core warp shape LIBS m)
ft_module(toon DEPS core LIBS Threads::Threads m)
# Cairo is in the module facetoon-cairo.so (src/toon/cairo_api.h): only its header
target_include_directories(ft_obj_toon SYSTEM PRIVATE ${CAIRO_INCLUDE_DIRS})
ft_module(drive DEPS core io detect shape anim LIBS m)
# libsndfile is in the module facetoon-sndfile.so (src/drive/sndfile_api.h)
target_include_directories(ft_obj_drive SYSTEM PRIVATE ${SNDFILE_INCLUDE_DIRS})
ft_module(encode DEPS core io drive LIBS ft_gif PkgConfig::IMAGEQUANT PkgConfig::WEBP ${CMAKE_DL_LIBS} Threads::Threads m)

# The video support module (src/av/, see src/av/av_module.h): everything
# that links FFmpeg's libav*, loaded by libfacetoon on first use of a video
# format, so that nothing else maps libavcodec's world of codec libraries.
file(GLOB FT_AV_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/av/*.c)
add_library(facetoon_av MODULE ${FT_AV_SRC} ${CMAKE_SOURCE_DIR}/src/core/alloc.c)
set_target_properties(facetoon_av PROPERTIES OUTPUT_NAME facetoon-av PREFIX ""
  C_VISIBILITY_PRESET hidden)
target_include_directories(facetoon_av PRIVATE ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(facetoon_av PRIVATE PkgConfig::AV PkgConfig::AVIN Threads::Threads m)
# inside the module the library functions it calls go through the host
# table (av_host_calls.c); its decoder is ft__avm_* (av/av_module.h)
target_compile_definitions(facetoon_av PRIVATE
  ft_image_create=ft__avh_image_create ft_image_destroy=ft__avh_image_destroy
  ft_image_convert=ft__avh_image_convert ft_image_load=ft__avh_image_load
  ft_audio_free=ft__avh_audio_free ft_strerror=ft__avh_strerror
  ft__enc_write=ft__avh_enc_write
  ft_output_temp_path=ft__avh_output_temp_path ft_output_is_direct=ft__avh_output_is_direct
  ft_output_abort=ft__avh_output_abort)
if(NOT FT_SANITIZE)
  target_link_options(facetoon_av PRIVATE -Wl,-z,defs)
endif()
add_dependencies(ft_mod_encode facetoon_av)
install(TARGETS facetoon_av LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/facetoon)
# Thin modules over the optional libraries of the toon strokes (Cairo), sound
# files (libsndfile) and `facetoon serve` (libmicrohttpd): src/ext/<name>.c
# exports its library's function table (core/module.h), dlopen'ed on first
# use, so that no other run maps those libraries and what they pull in.
function(ft_ext_module name header_dir lib)
  add_library(facetoon_${name} MODULE ${CMAKE_SOURCE_DIR}/src/ext/${name}.c)
  set_target_properties(facetoon_${name} PROPERTIES OUTPUT_NAME facetoon-${name}
    PREFIX "" C_VISIBILITY_PRESET hidden)
  target_include_directories(facetoon_${name} PRIVATE ${CMAKE_SOURCE_DIR}/include
    ${CMAKE_SOURCE_DIR}/src ${header_dir})
  target_link_libraries(facetoon_${name} PRIVATE ${lib})
  if(NOT FT_SANITIZE)
    target_link_options(facetoon_${name} PRIVATE -Wl,-z,defs)
  endif()
  install(TARGETS facetoon_${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/facetoon)
endfunction()
ft_ext_module(cairo ${CMAKE_SOURCE_DIR}/src/toon PkgConfig::CAIRO)
ft_ext_module(sndfile ${CMAKE_SOURCE_DIR}/src/drive PkgConfig::SNDFILE)
ft_ext_module(http ${CMAKE_SOURCE_DIR}/cli/serve PkgConfig::MHD)
add_dependencies(ft_mod_toon facetoon_cairo)
add_dependencies(ft_mod_drive facetoon_sndfile)
ft_module(pipeline DEPS core io warp detect shape anim caricature toon encode LIBS m)
# (the toon style asks for the Cairo module up front: toon/cairo_api.h)
target_include_directories(ft_obj_pipeline SYSTEM PRIVATE ${CAIRO_INCLUDE_DIRS})

set(FT_OBJECTS "")
foreach(m ${FT_MODULES})
  list(APPEND FT_OBJECTS $<TARGET_OBJECTS:ft_obj_${m}>)
endforeach()
list(REMOVE_DUPLICATES FT_ALL_LIBS)

# The shared library's ABI number (its SONAME, libfacetoon.so.N): bumped at
# every incompatible change of the public API, independently of the release
# version. 1: ft_last_error() replaced the detail/cap parameters and the
# per-object error getters; ft_pipeline_opts.fit_method is an ft_fit_method.
# 2: ft_shape_train_opts grew past its reserved fields (the cascade's
# training options, pts_origin, the augmentation options) and ft_face_measure
# holds the eye, mouth and brow patches: both are allocated by the caller.
set(FT_SOVERSION 2)
add_library(facetoon_shared SHARED ${FT_OBJECTS})
set_target_properties(facetoon_shared PROPERTIES OUTPUT_NAME facetoon
  VERSION ${PROJECT_VERSION} SOVERSION ${FT_SOVERSION}
  C_VISIBILITY_PRESET hidden)
target_link_libraries(facetoon_shared PRIVATE ${FT_ALL_LIBS})
target_include_directories(facetoon_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)

add_library(facetoon_static STATIC ${FT_OBJECTS})
set_target_properties(facetoon_static PROPERTIES OUTPUT_NAME facetoon)
target_link_libraries(facetoon_static PUBLIC ${FT_ALL_LIBS})
target_include_directories(facetoon_static PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)

# ---------------------------------------------------------------------------
# The command-line tool.
# ---------------------------------------------------------------------------
file(GLOB FT_CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.c)
add_executable(facetoon ${FT_CLI_SRC})
target_include_directories(facetoon PRIVATE ${CMAKE_SOURCE_DIR}/cli ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(facetoon PRIVATE FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  FT_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/facetoon")
target_link_libraries(facetoon PRIVATE facetoon_static PkgConfig::CJSON Threads::Threads)
# `facetoon serve`: the web studio (cli/serve/), its page (web/) compiled in.
include(${CMAKE_SOURCE_DIR}/cli/serve/serve.cmake)
target_link_libraries(facetoon PRIVATE facetoon_serve)

# ---------------------------------------------------------------------------
# Install + pkg-config.
# ---------------------------------------------------------------------------
configure_file(${CMAKE_SOURCE_DIR}/cmake/facetoon.pc.in ${CMAKE_BINARY_DIR}/facetoon.pc @ONLY)
install(TARGETS facetoon facetoon_shared facetoon_static
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/facetoon DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/facetoon.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/facetoon/models
  FILES_MATCHING PATTERN "*.ftsm")
# The default cascades of include/facetoon/detect.h (opencv-data), compiled
# at build time into the data folder's cascades/ (src/detect/cascade_bin.c):
# the library reads those instead of parsing the XML while the XML is the
# file they were made from (path, size, mtime), else it parses the XML.
add_executable(ft_cascade_compile ${CMAKE_SOURCE_DIR}/tools/cascade_compile.c)
target_include_directories(ft_cascade_compile PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(ft_cascade_compile PRIVATE ft_mod_detect)
add_dependencies(ft_cascade_compile facetoon_xml)
# ft_model_upgrade IN [OUT]: a shape model rewritten in the current format
# version (tools/model_upgrade.c; doc/model-format.md)
add_executable(ft_model_upgrade ${CMAKE_SOURCE_DIR}/tools/model_upgrade.c)
target_include_directories(ft_model_upgrade PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(ft_model_upgrade PRIVATE facetoon_static)
set(FT_CASCADE_FILES "")
set(FT_CASCADE_ARGS "")
foreach(xml /usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml
            /usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml
            /usr/share/opencv4/haarcascades/haarcascade_eye.xml)
  if(EXISTS ${xml})
    get_filename_component(base ${xml} NAME_WE)
    set(ftc ${CMAKE_BINARY_DIR}/share/facetoon/cascades/${base}.ftc)
    add_custom_command(OUTPUT ${ftc}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/share/facetoon/cascades
      COMMAND ft_cascade_compile ${xml} ${ftc}
      DEPENDS ${xml} ft_cascade_compile
      COMMENT "Compiling the cascade ${base}" VERBATIM)
    list(APPEND FT_CASCADE_FILES ${ftc})
  endif()
endforeach()
add_custom_target(ft_cascades ALL DEPENDS ${FT_CASCADE_FILES})
install(FILES ${FT_CASCADE_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/facetoon/cascades)

# the build tree's data folder (the library never reads the source tree)
file(GLOB FT_MODEL_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/*.ftsm)
foreach(f ${FT_MODEL_FILES})
  get_filename_component(fn ${f} NAME)
  configure_file(${f} ${CMAKE_BINARY_DIR}/share/facetoon/models/${fn} COPYONLY)
endforeach()

if(FT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(python)   # the Python binding's pytest suite
endif()
if(FT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
