# Fuzzing: every fuzz/fuzz_<name>.c defines LLVMFuzzerTestOneInput.
#
#  * Normal build (any compiler): fuzz_<name>_replay = the target + the
#    standalone main, run by ctest as fuzz_replay_<name> over the generated
#    seeds (ft_fuzz_seeds), the committed corpus fuzz/corpus/<name>/ and the
#    pinned crashers fuzz/regress/<name>/.
#  * -DFT_FUZZ=ON with clang: also fuzz_<name>, a libFuzzer binary, and the
#    whole library is compiled with -fsanitize=fuzzer-no-link,address,undefined.
#        CC=clang cmake -S . -B build-fuzz -G Ninja -DFT_FUZZ=ON
#        ninja -C build-fuzz fuzz_image && build-fuzz/fuzz/fuzz_image \
#            -max_total_time=600 build-fuzz/fuzz/corpus/image build-fuzz/fuzz/seeds/image
#  See FUZZING.md.
option(FT_FUZZ "Build libFuzzer targets (needs clang)" OFF)

file(GLOB FT_FUZZ_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)

if(FT_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FT_FUZZ=ON needs clang: CC=clang cmake -DFT_FUZZ=ON ...")
  endif()
  set(FT_FUZZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined
                  -fno-omit-frame-pointer)
  # Instrument the library for coverage and memory errors. Consumers of the
  # archives (tests, tools) then need the sanitizer runtimes at link time.
  foreach(m ${FT_MODULES})
    target_compile_options(ft_obj_${m} PRIVATE -fsanitize=fuzzer-no-link ${FT_FUZZ_SAN})
    target_link_options(ft_mod_${m} INTERFACE -fsanitize=address,undefined)
  endforeach()
  target_link_options(facetoon_static INTERFACE -fsanitize=address,undefined)
  # PUBLIC: an executable linking the shared library (python/ft_py_abi_layout)
  # needs the sanitizer runtimes too, which clang puts only in executables
  target_link_options(facetoon_shared PUBLIC -fsanitize=address,undefined)
endif()

# Seed corpora, generated in code.
add_executable(ft_fuzz_seeds make_seeds.c)
target_include_directories(ft_fuzz_seeds PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(ft_fuzz_seeds PRIVATE facetoon_static PkgConfig::PNG
                      PkgConfig::JPEG z m)
set(FT_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
add_custom_command(OUTPUT ${FT_FUZZ_SEEDS}/.stamp
  COMMAND ft_fuzz_seeds ${FT_FUZZ_SEEDS} ${CMAKE_SOURCE_DIR}/data/astronaut.png
  COMMAND ${CMAKE_COMMAND} -E touch ${FT_FUZZ_SEEDS}/.stamp
  DEPENDS ft_fuzz_seeds
  COMMENT "Generating fuzz seed corpora")
add_custom_target(ft_fuzz_seed_corpus ALL DEPENDS ${FT_FUZZ_SEEDS}/.stamp)

# Extra inputs replayed with a target when they exist on this machine
# (cascades of the opencv-data package, the shipped shape model).
set(FT_FUZZ_EXTRA_detector
  /usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml
  /usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml
  /usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml)
set(FT_FUZZ_EXTRA_shape_model ${CMAKE_SOURCE_DIR}/models)

foreach(src ${FT_FUZZ_SRCS})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" t ${name})
  set(extra_src "")
  set(extra_inc "")
  if(t MATCHES "^cli")
    # the tool's sources but its main()
    file(GLOB extra_src CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.c)
    list(REMOVE_ITEM extra_src ${CMAKE_SOURCE_DIR}/cli/main.c)
    set(extra_inc ${CMAKE_SOURCE_DIR}/cli)
  endif()

  add_executable(${name}_replay ${src} standalone_main.c ${extra_src})
  target_include_directories(${name}_replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             ${CMAKE_SOURCE_DIR}/src ${extra_inc})
  target_compile_definitions(${name}_replay PRIVATE FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    FT_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/facetoon")
  target_link_libraries(${name}_replay PRIVATE facetoon_static m)
  if(t MATCHES "^cli")
    target_link_libraries(${name}_replay PRIVATE facetoon_serve) # cmd_serve.c
  endif()
  if(FT_BUILD_TESTS)
    add_test(NAME fuzz_replay_${t}
      COMMAND ${name}_replay ${FT_FUZZ_SEEDS}/${t}
              ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
              ${CMAKE_CURRENT_SOURCE_DIR}/regress/${t} ${FT_FUZZ_EXTRA_${t}})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  endif()

  if(FT_FUZZ)
    add_executable(${name} ${src} ${extra_src})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                               ${CMAKE_SOURCE_DIR}/src ${extra_inc})
    target_compile_definitions(${name} PRIVATE FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      FT_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/facetoon")
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${FT_FUZZ_SAN})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE facetoon_static m)
    if(t MATCHES "^cli")
      target_link_libraries(${name} PRIVATE facetoon_serve)
    endif()
  endif()
endforeach()

ft_tsan_tests()   # FT_TSAN: the tests' TSAN_OPTIONS and timeouts (CMakeLists.txt)
