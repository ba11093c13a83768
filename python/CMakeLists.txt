# The Python package's tests as one ctest test, python_pytest: a venv in the
# build folder (Debian's /usr/bin/python3 -m venv --system-site-packages), the
# package pip-installed into it offline, pytest against the just-built
# libfacetoon.so (FACETOON_LIBRARY). Skipped (exit 77, with the reason) when
# Debian's python3-cffi / python3-numpy / python3-pytest are missing.
# In a sanitizer build (FT_SANITIZE) the library needs the ASan runtime
# loaded first: LD_PRELOAD is set to the compiler's libasan.so, and leak
# checking is off for the interpreter (CPython keeps its objects at exit).
# Likewise libtsan.so in a ThreadSanitizer build (FT_TSAN): a dlopen()ed
# libtsan cannot get its static TLS block.
set(FT_PYTHON /usr/bin/python3 CACHE FILEPATH "Python for the binding's tests (Debian's)")

add_executable(ft_py_abi_layout ${CMAKE_CURRENT_SOURCE_DIR}/tests/abi_layout.c)
target_link_libraries(ft_py_abi_layout PRIVATE facetoon_shared)

set(FT_PY_PRELOAD "")
set(FT_PY_SANLIB "")
if(FT_SANITIZE)
  set(FT_PY_SANLIB libasan.so)
elseif(FT_TSAN)
  set(FT_PY_SANLIB libtsan.so)
endif()
if(FT_PY_SANLIB)
  execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=${FT_PY_SANLIB}
                  OUTPUT_VARIABLE FT_PY_PRELOAD OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT IS_ABSOLUTE "${FT_PY_PRELOAD}" OR NOT EXISTS "${FT_PY_PRELOAD}")
    set(FT_PY_PRELOAD none)   # e.g. clang's static runtime: the test skips, saying so
  endif()
endif()

add_test(NAME python_pytest
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/run-pytest.sh)
set_tests_properties(python_pytest PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
  ENVIRONMENT "FT_PYTHON=${FT_PYTHON};FT_PY_SRC=${CMAKE_CURRENT_SOURCE_DIR};FT_PY_WORK=${CMAKE_CURRENT_BINARY_DIR};FACETOON_LIBRARY=$<TARGET_FILE:facetoon_shared>;FT_ABI_LAYOUT=$<TARGET_FILE:ft_py_abi_layout>;FT_CLI=$<TARGET_FILE:facetoon>;FT_SAMPLE=${CMAKE_SOURCE_DIR}/data/astronaut.png;FT_PY_PRELOAD=${FT_PY_PRELOAD}")
ft_tsan_tests()   # FT_TSAN: the tests' TSAN_OPTIONS and timeouts (CMakeLists.txt)
